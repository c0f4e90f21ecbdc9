#pragma once
// Fixed timestamps for the one object header whose times HDF5 will not leave out.
//
// A file with paged file space keeps its settings in a superblock extension, an object
// header that HDF5 creates from its default group creation list: it always stores the
// wall clock (access, modification, change, birth), whatever obj_track_times says for
// every other object. An archive must be the same bytes for the same job, so after the
// file is closed the writer sets those four times to the archive's `created` time and
// seals the header again (its chunk-0 checksum, Jenkins' lookup3, as the HDF5 file format
// specification gives it).

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "engine/core/status.h"

namespace motionmill::io {

// Bob Jenkins' lookup3 `hashlittle` of `bytes` with initial value `init` (the checksum of
// HDF5's object headers, superblocks and B-tree v2 nodes; init 0 there).
std::uint32_t lookup3_checksum(std::span<const std::uint8_t> bytes, std::uint32_t init = 0);

// Sets the four times of the superblock extension's header in the closed HDF5 file at
// `path` to `seconds` and rewrites the header's checksum. A file without an extension
// (superblock versions 0 and 1 have none), or whose extension stores no times, is left
// as it is. Errors (with the file): not an HDF5 file with its superblock at offset 0,
// addresses other than 8 bytes, a damaged or truncated header, a checksum that does not
// match before the change (nothing is written then), or I/O.
Status set_superblock_extension_times(const std::string& path, std::uint32_t seconds);

}  // namespace motionmill::io
