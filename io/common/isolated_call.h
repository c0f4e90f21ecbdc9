#pragma once
// call_isolated(fn): fn runs in a forked child process and its answer comes back through a
// pipe, so that a library call that can crash on damaged input (HDF5 1.10 on some files
// damaged by a kill -9, see io/hdf5/h5_io.cpp) gives an error instead of taking the
// process down. The child inherits this process's memory, so it sees what this process
// would have seen; it leaves by _exit (no atexit handlers: a library must not close or
// flush this process's files from the child).
//   - fn's value or error comes back as it was (an error keeps its code and message; its
//     context, file and line, is the caller's to add).
//   - A child killed by a signal gives kInternal "crashed (signal N: name)"; one that gives
//     no answer in timeout_seconds is killed: kInternal "gave no answer in T s (stopped)".
//   - If no child can be made (fork or pipe fails), fn runs in this process.
// For calls made while no other thread of this process holds a lock the child needs (a
// forked child has only the calling thread): at a job's start, in inspect, in merge.

#include <functional>
#include <string>

#include "engine/core/result.h"
#include "engine/core/status.h"

namespace motionmill::io {

Result<std::string> call_isolated(const std::function<Result<std::string>()>& fn, int timeout_seconds = 120);

}  // namespace motionmill::io
