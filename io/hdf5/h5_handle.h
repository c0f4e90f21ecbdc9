#pragma once
// H5Handle: a move-only owner of one HDF5 identifier (hid_t) that closes it with the
// H5*close that matches its kind when it goes out of scope. Negative ids (the C API's
// failure value) are held as "invalid" and never closed.
// Thread-safety: HDF5 (Debian's serial build) is not thread-safe; every handle must be used
// and destroyed from one thread at a time (the archive writer stage).

#include <hdf5.h>

namespace motionmill::io {

// kObject: an id from H5Oopen (a group, dataset or named type), closed with H5Oclose.
enum class H5Kind { kFile, kGroup, kDataset, kDataspace, kDatatype, kPlist, kAttribute, kObject };

class H5Handle {
 public:
  H5Handle() = default;
  H5Handle(hid_t id, H5Kind kind) : id_(id), kind_(kind) {}
  ~H5Handle() { reset(); }

  H5Handle(const H5Handle&) = delete;
  H5Handle& operator=(const H5Handle&) = delete;
  H5Handle(H5Handle&& other) noexcept : id_(other.id_), kind_(other.kind_) { other.id_ = H5I_INVALID_HID; }
  H5Handle& operator=(H5Handle&& other) noexcept {
    if (this != &other) {
      reset();
      id_ = other.id_;
      kind_ = other.kind_;
      other.id_ = H5I_INVALID_HID;
    }
    return *this;
  }

  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  explicit operator bool() const { return valid(); }
  H5Kind kind() const { return kind_; }

  // Closes now. Returns the H5*close result (negative on failure; for a file that means
  // the final flush failed, so callers that care about durability check it). The error
  // stack is left for the caller to read.
  herr_t close() {
    if (!valid()) return 0;
    const hid_t id = id_;
    id_ = H5I_INVALID_HID;
    switch (kind_) {
      case H5Kind::kFile: return H5Fclose(id);
      case H5Kind::kGroup: return H5Gclose(id);
      case H5Kind::kDataset: return H5Dclose(id);
      case H5Kind::kDataspace: return H5Sclose(id);
      case H5Kind::kDatatype: return H5Tclose(id);
      case H5Kind::kPlist: return H5Pclose(id);
      case H5Kind::kAttribute: return H5Aclose(id);
      case H5Kind::kObject: return H5Oclose(id);
    }
    return -1;
  }
  void reset() { (void)close(); }

 private:
  hid_t id_ = H5I_INVALID_HID;
  H5Kind kind_ = H5Kind::kFile;
};

}  // namespace motionmill::io
