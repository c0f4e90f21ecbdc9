#pragma once
// Value-by-value comparison of motionmill archives for end-to-end tests: every dataset of
// a clip (root_translation, local_rotations, translations, positions, metric series,
// constraint series) and its metric attributes must be bit-identical. Float32 archives
// read back into doubles, so "bit-identical" is exact equality of the doubles read (NaN
// equal to NaN). Attributes that name the run (source path, config hash, created) are not
// compared.

#include <cmath>
#include <cstring>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "io/hdf5/archive_reader.h"

namespace motionmill::test {

// A clip's metric attribute by name (a test failure, and NaN, when it has none).
inline double metric(const io::ClipRecord& clip, const std::string& name) {
  for (const auto& [key, value] : clip.metrics)
    if (key == name) return value;
  ADD_FAILURE() << "no metric " << name;
  return std::nan("");
}

inline bool same_bits(double a, double b) {
  return a == b || (std::isnan(a) && std::isnan(b));
}

// The first difference between two clips, or "" when equal.
inline std::string clip_difference(const io::ClipRecord& a, const io::ClipRecord& b) {
  std::ostringstream d;
  const Motion& ma = a.motion;
  const Motion& mb = b.motion;
  if (ma.fps != mb.fps) return "fps differs";
  if (ma.num_joints != mb.num_joints) return "joint count differs";
  if (ma.num_frames() != mb.num_frames())
    return "frames " + std::to_string(ma.num_frames()) + " vs " + std::to_string(mb.num_frames());
  const auto j_of = [&](size_t i) { return std::to_string(i / static_cast<size_t>(std::max(1, ma.num_joints))); };
  for (size_t i = 0; i < ma.root_translations.size(); ++i)
    for (int c = 0; c < 3; ++c)
      if (!same_bits(ma.root_translations[i][c], mb.root_translations[i][c]))
        return "root_translation frame " + std::to_string(i) + ": " + std::to_string(ma.root_translations[i][c]) +
               " vs " + std::to_string(mb.root_translations[i][c]);
  for (size_t i = 0; i < ma.local_rotations.size(); ++i) {
    const Quat& qa = ma.local_rotations[i];
    const Quat& qb = mb.local_rotations[i];
    if (!same_bits(qa.w(), qb.w()) || !same_bits(qa.x(), qb.x()) || !same_bits(qa.y(), qb.y()) ||
        !same_bits(qa.z(), qb.z()))
      return "local_rotations frame " + j_of(i) + " index " + std::to_string(i);
  }
  if (ma.joint_translations.size() != mb.joint_translations.size()) return "translations presence differs";
  for (size_t i = 0; i < ma.joint_translations.size(); ++i)
    for (int c = 0; c < 3; ++c)
      if (!same_bits(ma.joint_translations[i][c], mb.joint_translations[i][c]))
        return "translations frame " + j_of(i) + " index " + std::to_string(i);
  if (ma.translation_animated != mb.translation_animated) return "translation_animated differs";
  if (a.positions.size() != b.positions.size()) return "positions presence/size differs";
  for (size_t i = 0; i < a.positions.size(); ++i)
    for (int c = 0; c < 3; ++c)
      if (!same_bits(a.positions[i][c], b.positions[i][c]))
        return "positions frame " + j_of(i) + " index " + std::to_string(i) + ": " +
               std::to_string(a.positions[i][c]) + " vs " + std::to_string(b.positions[i][c]);
  if (a.metrics.size() != b.metrics.size()) return "metric attribute count differs";
  for (size_t i = 0; i < a.metrics.size(); ++i) {
    if (a.metrics[i].first != b.metrics[i].first) return "metric names differ: " + a.metrics[i].first;
    if (!same_bits(a.metrics[i].second, b.metrics[i].second))
      return "metric " + a.metrics[i].first + ": " + std::to_string(a.metrics[i].second) + " vs " +
             std::to_string(b.metrics[i].second);
  }
  if (a.metric_series.size() != b.metric_series.size()) return "metric series count differs";
  for (size_t i = 0; i < a.metric_series.size(); ++i) {
    if (a.metric_series[i].first != b.metric_series[i].first) return "metric series names differ";
    const auto& sa = a.metric_series[i].second;
    const auto& sb = b.metric_series[i].second;
    if (sa.size() != sb.size() || (!sa.empty() && std::memcmp(sa.data(), sb.data(), sa.size() * sizeof(float)) != 0))
      return "metric series " + a.metric_series[i].first + " differs";
  }
  if (a.constraints.size() != b.constraints.size())
    return "constraint count " + std::to_string(a.constraints.size()) + " vs " + std::to_string(b.constraints.size());
  for (size_t i = 0; i < a.constraints.size(); ++i) {
    const io::ConstraintRecord& ca = a.constraints[i];
    const io::ConstraintRecord& cb = b.constraints[i];
    if (ca.type != cb.type || ca.joints != cb.joints || ca.first != cb.first || ca.last != cb.last ||
        !same_bits(ca.weight, cb.weight))
      return "constraint " + std::to_string(i) + " header differs";
    if (ca.series.size() != cb.series.size()) return "constraint " + std::to_string(i) + " series count differs";
    for (size_t s = 0; s < ca.series.size(); ++s)
      if (ca.series[s].second != cb.series[s].second)
        return "constraint " + std::to_string(i) + " series " + ca.series[s].first + " differs";
  }
  if (a.up_axis != b.up_axis) return "up_axis differs";
  if (a.status != b.status) return "status " + a.status + " vs " + b.status;
  return "";
}

inline std::vector<std::string> complete_clips(const io::ArchiveReader& r) {
  std::vector<std::string> out;
  for (const std::string& name : r.clip_names()) {
    Result<io::ClipRecord> c = r.read_clip(name);
    if (c.ok() && c->status == "complete") out.push_back(name);
  }
  return out;
}

// Both archives hold the same clips (names) and every clip's datasets are identical; the
// skeleton each clip names is the same skeleton too.
inline ::testing::AssertionResult archives_equal(const std::string& path_a, const std::string& path_b) {
  Result<io::ArchiveReader> a = io::ArchiveReader::open(path_a);
  if (!a.ok()) return ::testing::AssertionFailure() << a.status().to_string();
  Result<io::ArchiveReader> b = io::ArchiveReader::open(path_b);
  if (!b.ok()) return ::testing::AssertionFailure() << b.status().to_string();
  const std::vector<std::string> names = a->clip_names();
  if (names != b->clip_names())
    return ::testing::AssertionFailure() << path_a << " has " << names.size() << " clips, " << path_b << " has "
                                         << b->clip_names().size();
  if (names.empty()) return ::testing::AssertionFailure() << path_a << " has no clips";
  for (const std::string& name : names) {
    Result<io::ClipRecord> ca = a->read_clip(name);
    if (!ca.ok()) return ::testing::AssertionFailure() << ca.status().to_string();
    Result<io::ClipRecord> cb = b->read_clip(name);
    if (!cb.ok()) return ::testing::AssertionFailure() << cb.status().to_string();
    const std::string diff = clip_difference(*ca, *cb);
    if (!diff.empty()) return ::testing::AssertionFailure() << "clip " << name << ": " << diff;
    if (ca->skeleton != cb->skeleton)
      return ::testing::AssertionFailure() << "clip " << name << ": skeleton " << ca->skeleton << " vs "
                                           << cb->skeleton;
    Result<Skeleton> sa = a->read_skeleton(ca->skeleton);
    Result<Skeleton> sb = b->read_skeleton(cb->skeleton);
    if (!sa.ok() || !sb.ok()) return ::testing::AssertionFailure() << "clip " << name << ": skeleton unreadable";
    if (sa->num_joints() != sb->num_joints()) return ::testing::AssertionFailure() << "skeleton joint count";
    for (JointIndex j = 0; j < sa->num_joints(); ++j)
      if (sa->joint_name(j) != sb->joint_name(j) || sa->parent(j) != sb->parent(j) || sa->offset(j) != sb->offset(j))
        return ::testing::AssertionFailure() << "skeleton " << ca->skeleton << " joint " << j << " differs";
  }
  std::vector<std::string> fa, fb;
  for (const io::FailureRecord& f : a->failures()) fa.push_back(f.clip);
  for (const io::FailureRecord& f : b->failures()) fb.push_back(f.clip);
  if (fa != fb) return ::testing::AssertionFailure() << "failure lists differ";
  return ::testing::AssertionSuccess();
}

}  // namespace motionmill::test
