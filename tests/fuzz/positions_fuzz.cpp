// libFuzzer entry: a positions file (.csv when the first byte is even, else .npy) read as a
// run reads it must never crash, hang or give non-finite rotations: parse, match the
// columns to a topology listed child before parent, recover rotations standing up.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "engine/skeleton/parent_first_order.h"
#include "io/positions/positions.h"
#include "io/positions/topology_columns.h"
#include "io/positions/upright_recovery.h"

namespace {

// The names of tests/data/positions/chain5.csv (the seed), as a tree whose root has two
// children (a fit of several bones), listed with a child first.
motionmill::SkeletonDesc topology_in_file_order() {
  motionmill::SkeletonDesc d;
  d.joints = {{"Tip", "Link3", motionmill::Vec3(0, 0.5, 0), motionmill::Vec3(0, 0.1, 0)},
              {"Base", "", motionmill::Vec3(0, 1, 0), {}},
              {"Link1", "Base", motionmill::Vec3(0.2, 1, 0), {}},
              {"Link2", "Base", motionmill::Vec3(-0.2, 1, 0), {}},
              {"Link3", "Link2", motionmill::Vec3(0, 1, 0), {}}};
  return d;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace motionmill;
  if (size < 1) return 0;
  static const SkeletonDesc file_topology = topology_in_file_order();
  static const std::vector<size_t> order = *parent_first_order(file_topology);
  static const SkeletonDesc topology = reordered(file_topology, order);
  const std::string_view bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
  Result<io::PositionsData> p = data[0] % 2 == 0 ? io::parse_csv(bytes, "fuzz.csv") : io::parse_npy(bytes, "fuzz.npy");
  if (!p.ok() || p->num_joints != static_cast<int>(topology.joints.size()) || p->num_frames > 4096) return 0;
  std::vector<std::string> warnings;
  Result<std::vector<size_t>> columns = io::topology_columns(topology, order, p->joint_names, "fuzz", warnings);
  if (!columns.ok()) return 0;
  io::select_columns(p->positions, *columns);
  Result<RecoveredMotion> r = io::recover_upright(topology, p->positions, 30.0);
  if (!r.ok()) {
    (void)r.status().to_string();
    return 0;
  }
  for (const Quat& q : r->motion.local_rotations)
    if (!q.coeffs().allFinite() || std::abs(q.norm() - 1.0) > 1e-6) __builtin_trap();
  return 0;
}
