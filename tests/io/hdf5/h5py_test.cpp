// The archive as a Python user sees it: h5py reads strings as str, quaternions w first.
// Skipped when no python3 with h5py is installed (Debian: python3-h5py).

#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>

#include "io/hdf5/archive_writer.h"
#include "tests/io/hdf5/archive_test_helpers.h"

namespace motionmill::io {
namespace {

using test::make_archive_skeleton;
using test::make_full_clip;
using test::ScratchDir;

// Output of a shell command (stdout and stderr), or nothing when it fails.
bool run(const std::string& command, std::string& out) {
  out.clear();
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen((command + " 2>&1").c_str(), "r"), pclose);
  if (!pipe) return false;
  std::array<char, 4096> buf{};
  size_t got = 0;
  while ((got = std::fread(buf.data(), 1, buf.size(), pipe.get())) > 0) out.append(buf.data(), got);
  return pclose(pipe.release()) == 0;
}

// The first interpreter that can import h5py: python3 on PATH may be a private install
// (pyenv) that lacks Debian's python3-h5py, so the system one is tried too.
std::string find_python_with_h5py() {
  std::string out;
  for (const char* python : {"python3", "/usr/bin/python3"}) {
    if (run(std::string(python) + " -c 'import h5py'", out)) return python;
  }
  return {};
}

TEST(H5py, ReadsTheArchiveWithStrStringsAndWFirstQuaternions) {
  const std::string python = find_python_with_h5py();
  if (python.empty()) GTEST_SKIP() << "python3 with h5py not found (apt install python3-h5py)";
  ScratchDir dir;
  const std::string path = dir.path("lib.h5");
  const Skeleton skeleton = make_archive_skeleton();
  ClipRecord clip = make_full_clip("walk", skeleton, 8, 30);
  clip.motion.rotation(0, 1) = Quat(0.5, 0.5, -0.5, 0.5);  // w, x, y, z
  ArchiveOptions options;
  options.config_hash = "h";
  Result<ArchiveWriter> writer = ArchiveWriter::create(path, options);
  ASSERT_TRUE(writer.ok());
  ASSERT_TRUE(writer->write_skeleton("target", skeleton).ok());
  ASSERT_TRUE(writer->write_clip(clip).ok());
  ASSERT_TRUE(writer->close().ok());

  const std::string script = dir.path("read.py");
  {
    std::ofstream py(script);
    py << "import h5py, sys\n"
          "f = h5py.File(sys.argv[1], 'r')\n"
          "c = f['clips/walk']\n"
          "print(f.attrs['schema'], int(f.attrs['schema_version']), type(c.attrs['status']).__name__, c.attrs['status'])\n"
          "print(c['local_rotations'].shape, c['local_rotations'].dtype, list(c['local_rotations'][0, 1]), "
          "list(f['skeletons/target/names'].asstr()[:2]))\n";
  }
  std::string out;
  ASSERT_TRUE(run(python + " " + script + " " + path, out)) << out;
  EXPECT_EQ(out,
            "motionmill.archive 1 str complete\n"
            "(30, 7, 4) float32 [0.5, 0.5, -0.5, 0.5] ['j0', 'j1']\n");
}

// Compressed chunks are ours (level 1: io/hdf5/fast_deflate, 9: libdeflate; H5Dwrite_chunk,
// issue 7): h5py must undo them with the standard gzip + shuffle filters to exactly the
// values of an uncompressed archive of the same clip, across several chunks with a partial
// last one.
TEST(H5py, ReadsOurDeflatedChunksToTheValuesOfAnUncompressedArchive) {
  const std::string python = find_python_with_h5py();
  if (python.empty()) GTEST_SKIP() << "python3 with h5py not found (apt install python3-h5py)";
  ScratchDir dir;
  const Skeleton skeleton = make_archive_skeleton();
  const ClipRecord clip = make_full_clip("walk", skeleton, 13, 2500);  // chunks of 1024 rows: 3
  for (const int level : {0, 1, 9}) {
    ArchiveOptions options;
    options.compression = level;
    Result<ArchiveWriter> writer = ArchiveWriter::create(dir.path("l" + std::to_string(level) + ".h5"), options);
    ASSERT_TRUE(writer.ok()) << writer.status().to_string();
    ASSERT_TRUE(writer->write_skeleton("target", skeleton).ok());
    const Status s = writer->write_clip(clip);
    ASSERT_TRUE(s.ok()) << s.to_string();
    ASSERT_TRUE(writer->close().ok());
  }
  const std::string script = dir.path("compare.py");
  {
    std::ofstream py(script);
    py << "import h5py, numpy, sys\n"
          "plain = h5py.File(sys.argv[1], 'r')['clips/walk']\n"
          "for path in sys.argv[2:]:\n"
          "    c = h5py.File(path, 'r')['clips/walk']\n"
          "    for name in ('local_rotations', 'positions', 'root_translation'):\n"
          "        d = c[name]\n"
          "        n = d.id.get_num_chunks()\n"
          "        stored = sum(d.id.get_chunk_info(i).size for i in range(n))\n"
          "        print(name, d.compression, d.compression_opts, d.shuffle, n,\n"
          "              numpy.array_equal(d[()], plain[name][()]), stored < d.size * 4)\n";
  }
  std::string out;
  ASSERT_TRUE(run(python + " " + script + " " + dir.path("l0.h5") + " " + dir.path("l1.h5") + " " +
                      dir.path("l9.h5"),
                  out))
      << out;
  EXPECT_EQ(out,
            "local_rotations gzip 1 True 3 True True\n"
            "positions gzip 1 True 3 True True\n"
            "root_translation gzip 1 True 3 True True\n"
            "local_rotations gzip 9 True 3 True True\n"
            "positions gzip 9 True 3 True True\n"
            "root_translation gzip 9 True 3 True True\n");
}

}  // namespace
}  // namespace motionmill::io
