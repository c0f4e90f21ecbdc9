#include "io/hdf5/h5_io.h"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <new>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_group.h>

#include "io/common/isolated_call.h"
#include "io/hdf5/chunk_codec.h"

namespace motionmill::io::h5 {

namespace {

herr_t innermost_message(unsigned n, const H5E_error2_t* err, void* data) {
  // H5E_WALK_UPWARD starts at the most specific record: the one that says what went wrong.
  if (n == 0 && err != nullptr && err->desc != nullptr) *static_cast<std::string*>(data) = err->desc;
  return 0;
}

H5Handle scalar_space() { return H5Handle(H5Screate(H5S_SCALAR), H5Kind::kDataspace); }

H5Handle simple_space(std::span<const hsize_t> dims) {
  return H5Handle(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Kind::kDataspace);
}

H5Handle vlen_utf8_type() {
  H5Handle t(H5Tcopy(H5T_C_S1), H5Kind::kDatatype);
  if (!t) return t;
  if (H5Tset_size(t.get(), H5T_VARIABLE) < 0 || H5Tset_cset(t.get(), H5T_CSET_UTF8) < 0) return H5Handle();
  return t;
}

Status write_attr(hid_t obj, const std::string& name, hid_t type, hid_t space, const void* value,
                  const Where& where) {
  // Attributes are rewritten in place when they exist (the status of a re-marked clip).
  // Created first and looked up only when that fails: nearly every attribute is new (a
  // contacts job writes six on each of its 148 constraint groups per clip), and the lookup
  // is a call into HDF5 each.
  H5Handle attr(H5Acreate2(obj, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT), H5Kind::kAttribute);
  if (!attr && H5Aexists(obj, name.c_str()) > 0) {
    if (H5Adelete(obj, name.c_str()) < 0) return hdf5_error(where, "cannot replace attribute \"" + name + "\"");
    attr = H5Handle(H5Acreate2(obj, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT), H5Kind::kAttribute);
  }
  if (!attr) return hdf5_error(where, "cannot create attribute \"" + name + "\"");
  if (H5Awrite(attr.get(), type, value) < 0) return hdf5_error(where, "cannot write attribute \"" + name + "\"");
  if (attr.close() < 0) return hdf5_error(where, "cannot close attribute \"" + name + "\"");
  return {};
}

Result<H5Handle> open_attr(hid_t obj, const std::string& name, const Where& where) {
  if (H5Aexists(obj, name.c_str()) <= 0)
    return archive_error(ErrorCode::kBadStructure, where, "missing attribute \"" + name + "\"");
  H5Handle attr(H5Aopen(obj, name.c_str(), H5P_DEFAULT), H5Kind::kAttribute);
  if (!attr) return hdf5_error(where, "cannot open attribute \"" + name + "\"");
  return attr;
}

Result<hssize_t> attr_num_elements(hid_t attr, const std::string& name, const Where& where) {
  H5Handle space(H5Aget_space(attr), H5Kind::kDataspace);
  if (!space) return hdf5_error(where, "cannot read the shape of attribute \"" + name + "\"");
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  if (n < 0) return hdf5_error(where, "cannot read the shape of attribute \"" + name + "\"");
  return n;
}

Result<std::string> read_string_attr_value(hid_t attr, const std::string& name, const Where& where) {
  H5Handle ftype(H5Aget_type(attr), H5Kind::kDatatype);
  if (!ftype) return hdf5_error(where, "cannot read the type of attribute \"" + name + "\"");
  if (H5Tget_class(ftype.get()) != H5T_STRING)
    return archive_error(ErrorCode::kBadStructure, where, "attribute \"" + name + "\" is not a string");
  MOTIONMILL_ASSIGN_OR_RETURN(const hssize_t n, attr_num_elements(attr, name, where));
  if (n != 1)
    return archive_error(ErrorCode::kBadStructure, where,
                         "attribute \"" + name + "\" holds " + std::to_string(n) + " strings, expected 1");
  const htri_t is_vlen = H5Tis_variable_str(ftype.get());
  if (is_vlen < 0) return hdf5_error(where, "cannot read the type of attribute \"" + name + "\"");
  if (is_vlen > 0) {
    H5Handle mtype = vlen_utf8_type();
    if (!mtype || H5Tset_cset(mtype.get(), H5Tget_cset(ftype.get())) < 0)
      return hdf5_error(where, "cannot make a string type");
    char* buf = nullptr;
    if (H5Aread(attr, mtype.get(), &buf) < 0) return hdf5_error(where, "cannot read attribute \"" + name + "\"");
    std::string out = buf != nullptr ? std::string(buf) : std::string();
    H5free_memory(buf);
    return out;
  }
  const size_t size = H5Tget_size(ftype.get());
  if (size == 0 || size > (size_t{1} << 30))
    return archive_error(ErrorCode::kBadStructure, where, "attribute \"" + name + "\" has a bad string size");
  H5Handle mtype(H5Tcopy(ftype.get()), H5Kind::kDatatype);
  if (!mtype) return hdf5_error(where, "cannot make a string type");
  std::string out(size, '\0');
  if (H5Aread(attr, mtype.get(), out.data()) < 0)
    return hdf5_error(where, "cannot read attribute \"" + name + "\"");
  const size_t end = out.find('\0');
  if (end != std::string::npos) out.resize(end);
  while (!out.empty() && out.back() == ' ') out.pop_back();  // space-padded fixed strings
  return out;
}

Result<H5Handle> open_dataset(hid_t loc, const std::string& name, const Where& where) {
  if (!link_exists(loc, name)) return archive_error(ErrorCode::kBadStructure, where, "missing dataset");
  H5Handle ds(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), H5Kind::kDataset);
  if (!ds) return hdf5_error(where, "cannot open dataset");
  return ds;
}

Status check_read_size(const DatasetInfo& info, const Where& where, unsigned long long& out_count) {
  unsigned long long n = 1;
  for (const hsize_t d : info.dims) {
    if (d != 0 && n > kMaxElements / d)
      return archive_error(ErrorCode::kNumeric, where,
                           "dataset of shape " + shape_string(info.dims) + " is too large to read");
    n *= d;
  }
  if (n > kMaxElements)
    return archive_error(ErrorCode::kNumeric, where,
                         "dataset of shape " + shape_string(info.dims) + " is too large to read");
  out_count = n;
  return {};
}

const char* class_name(H5T_class_t c) {
  switch (c) {
    case H5T_INTEGER: return "integer";
    case H5T_FLOAT: return "float";
    case H5T_STRING: return "string";
    case H5T_COMPOUND: return "compound";
    case H5T_ENUM: return "enum";
    case H5T_ARRAY: return "array";
    case H5T_VLEN: return "vlen";
    default: return "other";
  }
}

template <class T>
Result<std::vector<T>> read_numeric(hid_t loc, const std::string& name, H5T_class_t expected_class,
                                    hid_t mem_type, const Where& where) {
  MOTIONMILL_ASSIGN_OR_RETURN(const DatasetInfo info, dataset_info(loc, name, where));
  if (info.type_class != expected_class)
    return archive_error(ErrorCode::kBadStructure, where,
                         std::string("type is ") + class_name(info.type_class) + ", expected " +
                             class_name(expected_class));
  unsigned long long count = 0;
  MOTIONMILL_RETURN_IF_ERROR(check_read_size(info, where, count));
  MOTIONMILL_ASSIGN_OR_RETURN(H5Handle ds, open_dataset(loc, name, where));
  std::vector<T> out;
  try {
    out.resize(static_cast<size_t>(count));
  } catch (const std::bad_alloc&) {
    return archive_error(ErrorCode::kNumeric, where, "out of memory reading shape " + shape_string(info.dims));
  }
  if (count > 0 && H5Dread(ds.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    return hdf5_error(where, "cannot read dataset");
  return out;
}

template <class T>
Status write_simple(hid_t loc, const std::string& name, hid_t file_type, hid_t mem_type,
                    std::span<const T> values, const Where& where) {
  const hsize_t dims[1] = {values.size()};
  H5Handle space = simple_space(dims);
  if (!space) return hdf5_error(where, "cannot make a dataspace");
  H5Handle dcpl = untimed_create_plist(H5P_DATASET_CREATE);
  if (!dcpl) return hdf5_error(where, "cannot make a dataset property list");
  H5Handle ds(H5Dcreate2(loc, name.c_str(), file_type, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
              H5Kind::kDataset);
  if (!ds) return hdf5_error(where, "cannot create dataset");
  if (!values.empty() && H5Dwrite(ds.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()) < 0)
    return hdf5_error(where, "cannot write dataset");
  if (ds.close() < 0) return hdf5_error(where, "cannot close dataset");
  return {};
}

}  // namespace

void disable_auto_error_printing() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

Status hdf5_error(const Where& where, const std::string& what) {
  std::string inner;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, innermost_message, &inner);
  ErrorContext ctx;
  ctx.file = where.file;
  ctx.dataset = where.object;
  return Status(ErrorCode::kHdf5, inner.empty() ? what : what + ": " + inner, std::move(ctx));
}

Status archive_error(ErrorCode code, const Where& where, std::string message) {
  ErrorContext ctx;
  ctx.file = where.file;
  ctx.dataset = where.object;
  return Status(code, std::move(message), std::move(ctx));
}

std::string shape_string(std::span<const hsize_t> dims) {
  std::string s = "[";
  for (size_t i = 0; i < dims.size(); ++i) {
    if (i > 0) s += ",";
    s += std::to_string(dims[i]);
  }
  return s + "]";
}

H5Handle untimed_create_plist(hid_t cls) {
  H5Handle plist(H5Pcreate(cls), H5Kind::kPlist);
  if (!plist || H5Pset_obj_track_times(plist.get(), false) < 0) return H5Handle();
  return plist;
}

Status check_component_name(const std::string& name, const Where& where, const char* what) {
  if (name.empty() || name == "." || name.find('/') != std::string::npos || name.find('\0') != std::string::npos)
    return archive_error(ErrorCode::kInvalidArgument, where,
                         std::string(what) + " name \"" + name + "\" is not usable as an HDF5 name "
                         "(empty, \".\" or containing '/')");
  return {};
}

bool link_exists(hid_t loc, const std::string& path) {
  // H5Lexists fails (rather than saying no) when an intermediate component is missing,
  // so walk the path one component at a time.
  size_t pos = 0;
  while (pos <= path.size()) {
    size_t next = path.find('/', pos);
    if (next == std::string::npos) next = path.size();
    if (next > pos) {
      const std::string prefix = path.substr(0, next);
      if (H5Lexists(loc, prefix.c_str(), H5P_DEFAULT) <= 0) return false;
    }
    pos = next + 1;
  }
  return true;
}

Result<H5Handle> open_group(hid_t loc, const std::string& name, const Where& where) {
  if (!link_exists(loc, name)) return archive_error(ErrorCode::kNotFound, where, "missing group");
  H5Handle g(H5Gopen2(loc, name.c_str(), H5P_DEFAULT), H5Kind::kGroup);
  if (!g) return hdf5_error(where, "cannot open group");
  return g;
}

Result<H5Handle> create_group(hid_t loc, const std::string& name, const Where& where) {
  // Attributes stay in the object header (compact) up to kMaxCompactAttributes instead of
  // moving to dense storage after 8: HDF5 1.10.8 crashes in H5Ocopy when it copies
  // variable-length string attributes out of dense storage, and resume copies clip groups.
  // One list for the process, made at the first group: making one per group cost 2.8 us
  // of a constraint group's 63-66 (a standalone program). HDF5 calls are serialised (the
  // writer stage), and the list is destroyed at exit before HDF5's own atexit handler runs
  // (registered earlier, when the library first started).
  static const H5Handle gcpl = [] {
    H5Handle plist = untimed_create_plist(H5P_GROUP_CREATE);
    if (plist && H5Pset_attr_phase_change(plist.get(), kMaxCompactAttributes, kMaxCompactAttributes - 1) < 0)
      plist = H5Handle();
    return plist;
  }();
  if (!gcpl) return hdf5_error(where, "cannot make a group property list");
  H5Handle g(H5Gcreate2(loc, name.c_str(), H5P_DEFAULT, gcpl.get(), H5P_DEFAULT), H5Kind::kGroup);
  if (!g) return hdf5_error(where, "cannot create group");
  return g;
}

Result<H5Handle> require_group(hid_t loc, const std::string& name, const Where& where) {
  if (link_exists(loc, name)) return open_group(loc, name, where);
  return create_group(loc, name, where);
}

namespace {

Result<std::vector<std::string>> list_links(hid_t group, const Where& where) {
  std::vector<std::string> names;
  hsize_t index = 0;
  const auto collect = [](hid_t, const char* name, const H5L_info_t*, void* data) noexcept -> herr_t {
    try {
      static_cast<std::vector<std::string>*>(data)->emplace_back(name);
    } catch (...) {
      return -1;
    }
    return 0;
  };
  if (H5Literate(group, H5_INDEX_NAME, H5_ITER_INC, &index, collect, &names) < 0)
    return hdf5_error(where, "cannot list group members");
  std::sort(names.begin(), names.end());
  return names;
}

// list_links in a child process (io/common/isolated_call.h); the names come back each
// ended by '\0' (HDF5 link names are C strings).
Result<std::vector<std::string>> list_links_in_child(hid_t group, const Where& where) {
  Result<std::string> reply = call_isolated([&]() -> Result<std::string> {
    MOTIONMILL_ASSIGN_OR_RETURN(const std::vector<std::string> names, list_links(group, where));
    std::string joined;
    for (const std::string& name : names) joined.append(name).push_back('\0');
    return joined;
  });
  if (!reply.ok()) {
    const Status& st = reply.status();
    if (st.code() == ErrorCode::kInternal)  // the child died
      return archive_error(ErrorCode::kHdf5, where,
                           "cannot list group members: the HDF5 library " + st.message() +
                               " reading them; the file is damaged");
    return archive_error(st.code(), where, st.message());
  }
  std::vector<std::string> names;
  for (size_t begin = 0; begin < reply->size();) {
    const size_t end = reply->find('\0', begin);
    if (end == std::string::npos) break;
    names.emplace_back(*reply, begin, end - begin);
    begin = end + 1;
  }
  return names;
}

}  // namespace

Result<std::vector<std::string>> child_names(hid_t group, const Where& where) {
  // Dense link storage (a fractal heap and a B-tree: groups of more than 8 links here) is
  // listed in a child process. On some such heaps damaged by a kill -9 during a flush,
  // HDF5 1.10.8 frees uninitialised pointers while unwinding the listing's error: seen as
  // a SIGSEGV in H5G__link_release_table from `motionmill inspect` of a leftover partial.
  // Compact groups (the links in the object header) are listed here.
  H5G_info_t info;
  if (H5Gget_info(group, &info) < 0) return hdf5_error(where, "cannot read the group's link storage");
  if (info.storage_type == H5G_STORAGE_TYPE_DENSE) return list_links_in_child(group, where);
  return list_links(group, where);
}

Result<bool> has_dense_attributes(hid_t group, const Where& where) {
  bool dense = false;
  const auto visit = [](hid_t, const char*, const H5O_info_t* info, void* data) noexcept -> herr_t {
    if (info->meta_size.attr.heap_size > 0 || info->meta_size.attr.index_size > 0) {
      *static_cast<bool*>(data) = true;
      return 1;  // stop: one is enough
    }
    return 0;
  };
  if (H5Ovisit2(group, H5_INDEX_NAME, H5_ITER_INC, visit, &dense, H5O_INFO_META_SIZE) < 0)
    return hdf5_error(where, "cannot inspect attribute storage");
  return dense;
}

Result<H5I_type_t> object_type(hid_t loc, const std::string& name, const Where& where) {
  H5Handle obj(H5Oopen(loc, name.c_str(), H5P_DEFAULT), H5Kind::kObject);
  if (!obj) return hdf5_error(where, "cannot open object");
  return H5Iget_type(obj.get());
}

Status write_attr_string(hid_t obj, const std::string& name, const std::string& value, const Where& where) {
  H5Handle type = vlen_utf8_type();
  H5Handle space = scalar_space();
  if (!type || !space) return hdf5_error(where, "cannot make a string type");
  const char* ptr = value.c_str();
  return write_attr(obj, name, type.get(), space.get(), &ptr, where);
}

Status write_attr_int32(hid_t obj, const std::string& name, std::int32_t value, const Where& where) {
  H5Handle space = scalar_space();
  if (!space) return hdf5_error(where, "cannot make a dataspace");
  return write_attr(obj, name, H5T_STD_I32LE, space.get(), &value, where);
}

Status write_attr_int64(hid_t obj, const std::string& name, std::int64_t value, const Where& where) {
  H5Handle space = scalar_space();
  if (!space) return hdf5_error(where, "cannot make a dataspace");
  return write_attr(obj, name, H5T_STD_I64LE, space.get(), &value, where);
}

Status write_attr_double(hid_t obj, const std::string& name, double value, const Where& where) {
  H5Handle space = scalar_space();
  if (!space) return hdf5_error(where, "cannot make a dataspace");
  return write_attr(obj, name, H5T_IEEE_F64LE, space.get(), &value, where);
}

Status write_attr_int64_array(hid_t obj, const std::string& name, std::span<const std::int64_t> values,
                              const Where& where) {
  const hsize_t dims[1] = {values.size()};
  H5Handle space = simple_space(dims);
  if (!space) return hdf5_error(where, "cannot make a dataspace");
  return write_attr(obj, name, H5T_STD_I64LE, space.get(), values.data(), where);
}

bool has_attr(hid_t obj, const std::string& name) { return H5Aexists(obj, name.c_str()) > 0; }

Result<std::vector<std::string>> attr_names(hid_t obj, const Where& where) {
  std::vector<std::string> names;
  hsize_t index = 0;
  const auto collect = [](hid_t, const char* name, const H5A_info_t*, void* data) noexcept -> herr_t {
    try {
      static_cast<std::vector<std::string>*>(data)->emplace_back(name);
    } catch (...) {
      return -1;
    }
    return 0;
  };
  if (H5Aiterate2(obj, H5_INDEX_NAME, H5_ITER_INC, &index, collect, &names) < 0)
    return hdf5_error(where, "cannot list attributes");
  std::sort(names.begin(), names.end());
  return names;
}

Result<H5T_class_t> attr_class(hid_t obj, const std::string& name, const Where& where) {
  MOTIONMILL_ASSIGN_OR_RETURN(H5Handle attr, open_attr(obj, name, where));
  H5Handle type(H5Aget_type(attr.get()), H5Kind::kDatatype);
  if (!type) return hdf5_error(where, "cannot read the type of attribute \"" + name + "\"");
  return H5Tget_class(type.get());
}

Result<std::string> read_attr_string(hid_t obj, const std::string& name, const Where& where) {
  MOTIONMILL_ASSIGN_OR_RETURN(H5Handle attr, open_attr(obj, name, where));
  return read_string_attr_value(attr.get(), name, where);
}

Result<double> read_attr_double(hid_t obj, const std::string& name, const Where& where) {
  MOTIONMILL_ASSIGN_OR_RETURN(const H5T_class_t cls, attr_class(obj, name, where));
  if (cls != H5T_FLOAT && cls != H5T_INTEGER)
    return archive_error(ErrorCode::kBadStructure, where,
                         "attribute \"" + name + "\" is " + class_name(cls) + ", expected a number");
  MOTIONMILL_ASSIGN_OR_RETURN(H5Handle attr, open_attr(obj, name, where));
  MOTIONMILL_ASSIGN_OR_RETURN(const hssize_t n, attr_num_elements(attr.get(), name, where));
  if (n != 1)
    return archive_error(ErrorCode::kBadStructure, where,
                         "attribute \"" + name + "\" holds " + std::to_string(n) + " values, expected 1");
  double value = 0;
  if (H5Aread(attr.get(), H5T_NATIVE_DOUBLE, &value) < 0)
    return hdf5_error(where, "cannot read attribute \"" + name + "\"");
  return value;
}

Result<std::int64_t> read_attr_int64(hid_t obj, const std::string& name, const Where& where) {
  MOTIONMILL_ASSIGN_OR_RETURN(std::vector<std::int64_t> values, read_attr_int64_array(obj, name, where));
  if (values.size() != 1)
    return archive_error(ErrorCode::kBadStructure, where,
                         "attribute \"" + name + "\" holds " + std::to_string(values.size()) +
                             " values, expected 1");
  return values[0];
}

Result<std::vector<std::int64_t>> read_attr_int64_array(hid_t obj, const std::string& name, const Where& where) {
  MOTIONMILL_ASSIGN_OR_RETURN(const H5T_class_t cls, attr_class(obj, name, where));
  if (cls != H5T_INTEGER)
    return archive_error(ErrorCode::kBadStructure, where,
                         "attribute \"" + name + "\" is " + class_name(cls) + ", expected an integer");
  MOTIONMILL_ASSIGN_OR_RETURN(H5Handle attr, open_attr(obj, name, where));
  MOTIONMILL_ASSIGN_OR_RETURN(const hssize_t n, attr_num_elements(attr.get(), name, where));
  if (n > (1 << 20))
    return archive_error(ErrorCode::kBadStructure, where, "attribute \"" + name + "\" is too large");
  std::vector<std::int64_t> values(static_cast<size_t>(n));
  if (n > 0 && H5Aread(attr.get(), H5T_NATIVE_INT64, values.data()) < 0)
    return hdf5_error(where, "cannot read attribute \"" + name + "\"");
  return values;
}

Result<std::string> read_attr_as_text(hid_t obj, const std::string& name, const Where& where) {
  MOTIONMILL_ASSIGN_OR_RETURN(const H5T_class_t cls, attr_class(obj, name, where));
  if (cls == H5T_STRING) return read_attr_string(obj, name, where);
  if (cls == H5T_INTEGER) {
    MOTIONMILL_ASSIGN_OR_RETURN(const std::vector<std::int64_t> values, read_attr_int64_array(obj, name, where));
    if (values.size() == 1) return std::to_string(values[0]);
    std::string s = "[";
    for (size_t i = 0; i < values.size(); ++i) s += (i > 0 ? ", " : "") + std::to_string(values[i]);
    return s + "]";
  }
  if (cls == H5T_FLOAT) {
    MOTIONMILL_ASSIGN_OR_RETURN(const double value, read_attr_double(obj, name, where));
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.17g", value);
    return std::string(buf);
  }
  return std::string("<") + class_name(cls) + " attribute>";
}

namespace {

// The chunk rows of a frame-major dataset (see write_f32): ~1024 frames, fewer when a
// frame row is large (keeps a chunk near 1 MiB, the size HDF5's default chunk cache holds).
hsize_t chunk_rows(std::span<const hsize_t> dims, hsize_t count) {
  const hsize_t row = count / dims[0];
  const hsize_t row_bytes = row * sizeof(float);
  const hsize_t max_rows = std::max<hsize_t>(1, (hsize_t{1} << 20) / row_bytes);
  return std::min<hsize_t>({dims[0], hsize_t{1024}, max_rows});
}

// The chunks of a frame-major float32 dataset of shape `dims` (chunk_rows rows each).
struct ChunkGrid {
  hsize_t frames = 0;      // rows in the dataset
  hsize_t rows = 0;        // frames per chunk
  size_t row_elems = 0;    // values per row
  size_t chunk_elems = 0;  // values per chunk
  size_t num_chunks = 0;
  explicit ChunkGrid(std::span<const hsize_t> dims) {
    hsize_t n = 1;
    for (const hsize_t d : dims) n *= d;
    frames = dims[0];
    rows = chunk_rows(dims, n);
    row_elems = static_cast<size_t>(n / dims[0]);
    chunk_elems = static_cast<size_t>(rows) * row_elems;
    num_chunks = static_cast<size_t>((dims[0] + rows - 1) / rows);
  }
  // Chunk i's values into `buffer` (chunk_elems): its rows from `fill`, and for the edge
  // chunk zeros after them (the fill value), as HDF5 stores edge chunks.
  std::span<const float> make(size_t i, const RowFill& fill, std::vector<float>& buffer) const {
    buffer.resize(chunk_elems);
    const hsize_t first = static_cast<hsize_t>(i) * rows;
    const hsize_t count = std::min(rows, frames - first);
    fill(first, count, buffer.data());
    std::fill(buffer.begin() + static_cast<std::ptrdiff_t>(count * row_elems), buffer.end(), 0.0f);
    return buffer;
  }
};

// Shuffle + deflate of every chunk done here, in parallel (tbb; the tasks touch no HDF5
// state), then each chunk handed to H5Dwrite_chunk on this thread with filter mask 0 (all
// filters of the dataset applied), in chunk order. Batches bound the memory held by
// compressed chunks to ~kBatch chunks; their buffers are reused from batch to batch.
Status write_compressed_chunks(hid_t ds, std::span<const hsize_t> dims, const RowFill& fill, int level,
                               const Where& where) {
  const ChunkGrid grid(dims);
  constexpr size_t kBatch = 64;
  std::vector<LargeVector<std::uint8_t>> encoded(std::min(kBatch, grid.num_chunks));
  std::vector<Status> statuses(encoded.size());
  std::vector<hsize_t> offset(dims.size(), 0);
  for (size_t first = 0; first < grid.num_chunks; first += kBatch) {
    const size_t n = std::min(kBatch, grid.num_chunks - first);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1), [&](const tbb::blocked_range<size_t>& r) {
      thread_local std::vector<float> values;  // this thread's chunk, reused
      for (size_t i = r.begin(); i != r.end(); ++i) {
        // No exception may leave a tbb task (it would escape write_clip): out of memory
        // becomes this chunk's Status.
        try {
          statuses[i] = encode_f32_chunk_into(grid.make(first + i, fill, values), level, encoded[i]);
        } catch (const std::bad_alloc&) {
          statuses[i] = Status(ErrorCode::kInternal, "out of memory while compressing");
        }
      }
    });
    for (size_t i = 0; i < n; ++i) {
      if (!statuses[i].ok())
        return archive_error(statuses[i].code(), where,
                             "cannot compress chunk " + std::to_string(first + i) + ": " + statuses[i].message());
      const LargeVector<std::uint8_t>& bytes = encoded[i];
      offset[0] = static_cast<hsize_t>(first + i) * grid.rows;
      if (H5Dwrite_chunk(ds, H5P_DEFAULT, 0, offset.data(), bytes.size(), bytes.data()) < 0)
        return hdf5_error(where, "cannot write chunk " + std::to_string(first + i));
    }
  }
  return {};
}

// Level 0: each chunk handed to H5Dwrite_chunk as it is. H5Dwrite would copy every chunk
// through the chunk cache, zeroing it first (a third of a plain clip's write). Double
// buffered: a task makes chunk i + 1 (the float conversion: 0.04 s of a 1M-frame job's
// 0.28 s write stage, the kernel's copy 0.16 s) while this thread writes chunk i, so that
// at two threads a long clip's conversion leaves the write, which is serial (one thread
// per file). Two buffers of ~0.5 MiB stay in L2 for the kernel's copy; they are the writer
// thread's, kept from dataset to dataset (fresh ones were zeroed by resize first).
Status write_raw_chunks(hid_t ds, std::span<const hsize_t> dims, const RowFill& fill, const Where& where) {
  const ChunkGrid grid(dims);
  std::vector<hsize_t> offset(dims.size(), 0);
  thread_local std::vector<float> writer_buffers[2];
  // The tasks below must fill this thread's buffers: by name, a thread_local is the
  // instance of the thread that runs the code.
  std::vector<float>* const buffers = writer_buffers;
  const auto make = [&](size_t i) -> Status {
    // No exception may leave a tbb task: out of memory becomes a Status.
    try {
      grid.make(i, fill, buffers[i % 2]);
    } catch (const std::bad_alloc&) {
      return archive_error(ErrorCode::kInternal, where, "out of memory while writing chunk " + std::to_string(i));
    }
    return {};
  };
  Status made = make(0);
  tbb::task_group next;
  for (size_t i = 0; i < grid.num_chunks; ++i) {
    MOTIONMILL_RETURN_IF_ERROR(std::move(made));
    Status made_next;
    if (i + 1 < grid.num_chunks) next.run([&, i] { made_next = make(i + 1); });
    offset[0] = static_cast<hsize_t>(i) * grid.rows;
    const std::vector<float>& chunk = buffers[i % 2];
    const bool wrote =
        H5Dwrite_chunk(ds, H5P_DEFAULT, 0, offset.data(), chunk.size() * sizeof(float), chunk.data()) >= 0;
    next.wait();
    if (!wrote) return hdf5_error(where, "cannot write chunk " + std::to_string(i));
    made = std::move(made_next);
  }
  return {};
}

}  // namespace

Status write_f32(hid_t loc, const std::string& name, std::span<const hsize_t> dims, const float* values,
                 int compression, const Where& where) {
  hsize_t per_row = 1;
  for (size_t d = 1; d < dims.size(); ++d) per_row *= dims[d];
  const RowFill copy = [values, per_row](hsize_t first, hsize_t rows, float* out) {
    std::copy_n(values + first * per_row, rows * per_row, out);
  };
  return write_f32_rows(loc, name, dims, copy, compression, where);
}

Status write_f32_rows(hid_t loc, const std::string& name, std::span<const hsize_t> dims, const RowFill& fill,
                      int compression, const Where& where) {
  H5Handle space = simple_space(dims);
  if (!space) return hdf5_error(where, "cannot make a dataspace of shape " + shape_string(dims));
  H5Handle dcpl = untimed_create_plist(H5P_DATASET_CREATE);
  if (!dcpl) return hdf5_error(where, "cannot make a dataset property list");
  hsize_t count = 1;
  for (const hsize_t d : dims) count *= d;
  if (compression >= 0 && !dims.empty() && count > 0) {
    // Chunks along frames so that readers can slice a frame range without reading the
    // whole clip (size: chunk_rows).
    std::vector<hsize_t> chunk(dims.begin(), dims.end());
    chunk[0] = chunk_rows(dims, count);
    if (H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data()) < 0)
      return hdf5_error(where, "cannot set chunking " + shape_string(chunk));
    if (compression > 0) {
      if (H5Pset_shuffle(dcpl.get()) < 0) return hdf5_error(where, "cannot enable the shuffle filter");
      if (H5Pset_deflate(dcpl.get(), static_cast<unsigned>(compression)) < 0)
        return hdf5_error(where, "cannot enable the deflate filter");
    }
  }
  H5Handle ds(H5Dcreate2(loc, name.c_str(), H5T_IEEE_F32LE, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
              H5Kind::kDataset);
  if (!ds) return hdf5_error(where, "cannot create dataset");
  if (compression > 0 && !dims.empty() && count > 0) {
    MOTIONMILL_RETURN_IF_ERROR(write_compressed_chunks(ds.get(), dims, fill, compression, where));
  } else if (compression == 0 && !dims.empty() && count > 0) {
    MOTIONMILL_RETURN_IF_ERROR(write_raw_chunks(ds.get(), dims, fill, where));
  } else if (count > 0) {
    std::vector<float> values(static_cast<size_t>(count));
    fill(0, dims.empty() ? 1 : dims[0], values.data());
    if (H5Dwrite(ds.get(), H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()) < 0)
      return hdf5_error(where, "cannot write dataset");
  }
  if (ds.close() < 0) return hdf5_error(where, "cannot close dataset");
  return {};
}

Status write_i32(hid_t loc, const std::string& name, std::span<const std::int32_t> values, const Where& where) {
  return write_simple(loc, name, H5T_STD_I32LE, H5T_NATIVE_INT32, values, where);
}

Status write_u8(hid_t loc, const std::string& name, std::span<const std::uint8_t> values, const Where& where) {
  return write_simple(loc, name, H5T_STD_U8LE, H5T_NATIVE_UINT8, values, where);
}

Status write_strings(hid_t loc, const std::string& name, std::span<const std::string> values, const Where& where) {
  H5Handle type = vlen_utf8_type();
  if (!type) return hdf5_error(where, "cannot make a string type");
  std::vector<const char*> ptrs;
  ptrs.reserve(values.size());
  for (const std::string& v : values) ptrs.push_back(v.c_str());
  return write_simple(loc, name, type.get(), type.get(), std::span<const char* const>(ptrs), where);
}

Result<DatasetInfo> dataset_info(hid_t loc, const std::string& name, const Where& where) {
  MOTIONMILL_ASSIGN_OR_RETURN(H5Handle ds, open_dataset(loc, name, where));
  H5Handle space(H5Dget_space(ds.get()), H5Kind::kDataspace);
  if (!space) return hdf5_error(where, "cannot read the dataset shape");
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0) return hdf5_error(where, "cannot read the dataset shape");
  DatasetInfo info;
  info.dims.resize(static_cast<size_t>(rank));
  if (rank > 0 && H5Sget_simple_extent_dims(space.get(), info.dims.data(), nullptr) < 0)
    return hdf5_error(where, "cannot read the dataset shape");
  H5Handle type(H5Dget_type(ds.get()), H5Kind::kDatatype);
  if (!type) return hdf5_error(where, "cannot read the dataset type");
  info.type_class = H5Tget_class(type.get());
  info.type_size = H5Tget_size(type.get());
  return info;
}

Result<std::vector<float>> read_f32(hid_t loc, const std::string& name, const Where& where) {
  return read_numeric<float>(loc, name, H5T_FLOAT, H5T_NATIVE_FLOAT, where);
}

Result<std::vector<std::int32_t>> read_i32(hid_t loc, const std::string& name, const Where& where) {
  return read_numeric<std::int32_t>(loc, name, H5T_INTEGER, H5T_NATIVE_INT32, where);
}

Result<std::vector<std::uint8_t>> read_u8(hid_t loc, const std::string& name, const Where& where) {
  return read_numeric<std::uint8_t>(loc, name, H5T_INTEGER, H5T_NATIVE_UINT8, where);
}

Result<std::vector<std::string>> read_strings(hid_t loc, const std::string& name, const Where& where) {
  MOTIONMILL_ASSIGN_OR_RETURN(const DatasetInfo info, dataset_info(loc, name, where));
  if (info.type_class != H5T_STRING)
    return archive_error(ErrorCode::kBadStructure, where,
                         std::string("type is ") + class_name(info.type_class) + ", expected string");
  unsigned long long count = 0;
  MOTIONMILL_RETURN_IF_ERROR(check_read_size(info, where, count));
  if (count > (1u << 24)) return archive_error(ErrorCode::kNumeric, where, "too many strings");
  MOTIONMILL_ASSIGN_OR_RETURN(H5Handle ds, open_dataset(loc, name, where));
  H5Handle ftype(H5Dget_type(ds.get()), H5Kind::kDatatype);
  if (!ftype) return hdf5_error(where, "cannot read the dataset type");
  std::vector<std::string> out;
  out.reserve(static_cast<size_t>(count));
  if (count == 0) return out;
  const htri_t is_vlen = H5Tis_variable_str(ftype.get());
  if (is_vlen < 0) return hdf5_error(where, "cannot read the dataset type");
  if (is_vlen > 0) {
    H5Handle mtype = vlen_utf8_type();
    if (!mtype || H5Tset_cset(mtype.get(), H5Tget_cset(ftype.get())) < 0)
      return hdf5_error(where, "cannot make a string type");
    std::vector<char*> buf(static_cast<size_t>(count), nullptr);
    if (H5Dread(ds.get(), mtype.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) < 0)
      return hdf5_error(where, "cannot read dataset");
    for (char* s : buf) out.emplace_back(s != nullptr ? s : "");
    H5Handle space(H5Dget_space(ds.get()), H5Kind::kDataspace);
    if (space) H5Dvlen_reclaim(mtype.get(), space.get(), H5P_DEFAULT, buf.data());
    return out;
  }
  const size_t size = info.type_size;
  if (size == 0 || size > (size_t{1} << 20))
    return archive_error(ErrorCode::kBadStructure, where, "bad fixed string size");
  H5Handle mtype(H5Tcopy(ftype.get()), H5Kind::kDatatype);
  if (!mtype) return hdf5_error(where, "cannot make a string type");
  std::string buf(size * static_cast<size_t>(count), '\0');
  if (H5Dread(ds.get(), mtype.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) < 0)
    return hdf5_error(where, "cannot read dataset");
  for (size_t i = 0; i < count; ++i) {
    std::string s = buf.substr(i * size, size);
    const size_t end = s.find('\0');
    if (end != std::string::npos) s.resize(end);
    while (!s.empty() && s.back() == ' ') s.pop_back();
    out.push_back(std::move(s));
  }
  return out;
}

}  // namespace motionmill::io::h5
