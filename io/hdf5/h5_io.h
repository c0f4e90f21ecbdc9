#pragma once
// Thin, Status-returning helpers over the HDF5 C API, shared by the archive writer, reader
// and summary (internal to io/hdf5; the public API is archive_writer.h / archive_reader.h).
//
// Errors: every failure is a Status with ErrorCode::kHdf5 (or kBadStructure when the
// file is readable HDF5 but not laid out as expected) whose ErrorContext has
// file = archive path and dataset = the HDF5 object path, and whose text ends with the
// innermost message of the HDF5 error stack (H5Ewalk2), e.g.
//   lib.h5:/: error: cannot open archive: file signature not found
// The stack is read right after the failing call, before any other HDF5 call clears it.
//
// Strings are written as variable-length UTF-8 (H5T_C_S1, H5T_VARIABLE, H5T_CSET_UTF8), so
// h5py reads them as str; readers also accept fixed-length strings (written by others).
// Float datasets are read through H5T_NATIVE_FLOAT (any stored float width converts);
// reads refuse datasets of more than kMaxElements elements (no unbounded allocation on a
// corrupt or hostile file).
// Thread-safety: none (HDF5 serial build); one thread at a time.

#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "engine/core/result.h"
#include "io/hdf5/h5_handle.h"

namespace motionmill::io::h5 {

inline constexpr unsigned long long kMaxElements = 1ull << 31;
// Groups made by create_group keep up to this many attributes in compact storage (see
// create_group); the writer refuses groups with more.
inline constexpr unsigned kMaxCompactAttributes = 1024;

// Where an operation happens: the archive path and the HDF5 object path ("/clips/walk").
struct Where {
  std::string file;
  std::string object;
  Where child(const std::string& name) const {
    return {file, object == "/" ? "/" + name : object + "/" + name};
  }
};

// Turns off HDF5's automatic printing of error stacks to stderr (idempotent; our Status
// carries the message instead).
void disable_auto_error_printing();

// kHdf5 Status "<what>: <innermost HDF5 message>" (just <what> when the stack is empty).
Status hdf5_error(const Where& where, const std::string& what);
// A Status of any code with the archive context.
Status archive_error(ErrorCode code, const Where& where, std::string message);

// "[240,53,4]".
std::string shape_string(std::span<const hsize_t> dims);

// A creation property list of class `cls` (H5P_FILE_CREATE, H5P_GROUP_CREATE,
// H5P_DATASET_CREATE) that does not stamp the object header with access / modify / change
// times: the archive's only time is its `created` attribute, so that a rerun can give the
// same bytes. Invalid handle on failure.
H5Handle untimed_create_plist(hid_t cls);

// A valid link name for one path component: non-empty, no '/', not "." (HDF5 rejects them).
Status check_component_name(const std::string& name, const Where& where, const char* what);

// ---- groups and links -------------------------------------------------------------------
// True when `path` (relative to loc, one or more components) exists; never fails.
bool link_exists(hid_t loc, const std::string& path);
Result<H5Handle> open_group(hid_t loc, const std::string& name, const Where& where);
Result<H5Handle> create_group(hid_t loc, const std::string& name, const Where& where);
// Opens the group or creates it when missing.
Result<H5Handle> require_group(hid_t loc, const std::string& name, const Where& where);
// Names of the links in a group, sorted (byte order). A damaged group that crashes the
// HDF5 library while it is listed gives an error, not a crash (see h5_io.cpp).
Result<std::vector<std::string>> child_names(hid_t group, const Where& where);
// True when `group` or any object below it keeps attributes in dense storage (which
// H5Ocopy of HDF5 1.10.8 cannot copy when they are variable-length strings).
Result<bool> has_dense_attributes(hid_t group, const Where& where);
// Identifier type of a link target: H5I_GROUP, H5I_DATASET, H5I_DATATYPE.
Result<H5I_type_t> object_type(hid_t loc, const std::string& name, const Where& where);

// ---- attributes (scalar unless stated) --------------------------------------------------
Status write_attr_string(hid_t obj, const std::string& name, const std::string& value, const Where& where);
Status write_attr_int32(hid_t obj, const std::string& name, std::int32_t value, const Where& where);
Status write_attr_int64(hid_t obj, const std::string& name, std::int64_t value, const Where& where);
Status write_attr_double(hid_t obj, const std::string& name, double value, const Where& where);
Status write_attr_int64_array(hid_t obj, const std::string& name, std::span<const std::int64_t> values,
                              const Where& where);

bool has_attr(hid_t obj, const std::string& name);
// Attribute names, sorted.
Result<std::vector<std::string>> attr_names(hid_t obj, const Where& where);
Result<H5T_class_t> attr_class(hid_t obj, const std::string& name, const Where& where);
Result<std::string> read_attr_string(hid_t obj, const std::string& name, const Where& where);
Result<double> read_attr_double(hid_t obj, const std::string& name, const Where& where);    // int or float
Result<std::int64_t> read_attr_int64(hid_t obj, const std::string& name, const Where& where);  // integer only
Result<std::vector<std::int64_t>> read_attr_int64_array(hid_t obj, const std::string& name, const Where& where);
// Any scalar string/integer/float attribute as text (integers in decimal, floats with 17
// significant digits); arrays as "[a, b]".
Result<std::string> read_attr_as_text(hid_t obj, const std::string& name, const Where& where);

// ---- datasets ---------------------------------------------------------------------------
// Storage of a frame-major dataset: chunked along dim 0 (min(dims[0], ~1024) rows, fewer
// when a row is large so a chunk stays near 1 MiB), shuffle + deflate(compression) when
// compression > 0, chunked without filters when 0. compression < 0 = contiguous (small
// per-skeleton tables). With compression > 0 the chunks are shuffled and deflated here
// (chunk_codec.h) in parallel with tbb, then stored with H5Dwrite_chunk on the calling
// thread: the file declares the standard filters, and its bytes do not depend on the
// thread count. Only the HDF5 calls need the single writer thread.
Status write_f32(hid_t loc, const std::string& name, std::span<const hsize_t> dims, const float* values,
                 int compression, const Where& where);
// The same dataset with its values made one chunk at a time: fill(first, rows, out) writes
// rows [first, first + rows) (rows x the values per row) to `out`. A clip's float32 copy
// then never exists whole: each chunk is converted into a reused buffer while it is hot in
// cache (a long clip's archive copy was 870 bytes a frame of fresh memory). `fill` may be
// called on several threads at once (compression > 0), for each row exactly once.
using RowFill = std::function<void(hsize_t first, hsize_t rows, float* out)>;
Status write_f32_rows(hid_t loc, const std::string& name, std::span<const hsize_t> dims, const RowFill& fill,
                      int compression, const Where& where);
Status write_i32(hid_t loc, const std::string& name, std::span<const std::int32_t> values, const Where& where);
Status write_u8(hid_t loc, const std::string& name, std::span<const std::uint8_t> values, const Where& where);
Status write_strings(hid_t loc, const std::string& name, std::span<const std::string> values, const Where& where);

// Shape and type class of a dataset, without reading it.
struct DatasetInfo {
  std::vector<hsize_t> dims;
  H5T_class_t type_class = H5T_NO_CLASS;
  size_t type_size = 0;
};
Result<DatasetInfo> dataset_info(hid_t loc, const std::string& name, const Where& where);

// Reads the whole dataset; checks the type class (float / integer / string) first.
Result<std::vector<float>> read_f32(hid_t loc, const std::string& name, const Where& where);
Result<std::vector<std::int32_t>> read_i32(hid_t loc, const std::string& name, const Where& where);
Result<std::vector<std::uint8_t>> read_u8(hid_t loc, const std::string& name, const Where& where);
Result<std::vector<std::string>> read_strings(hid_t loc, const std::string& name, const Where& where);

}  // namespace motionmill::io::h5
