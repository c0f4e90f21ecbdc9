#pragma once
// Result<T>: a value or the Status that explains why there is none.

#include <cassert>
#include <utility>
#include <variant>

#include "engine/core/status.h"

namespace motionmill {

template <class T>
class [[nodiscard]] Result {
 public:
  Result(T value) : storage_(std::move(value)) {}  // NOLINT: implicit by design
  Result(Status status) : storage_(std::move(status)) {  // NOLINT
    assert(!std::get<Status>(storage_).ok() && "Result built from an ok Status");
  }

  bool ok() const { return std::holds_alternative<T>(storage_); }
  explicit operator bool() const { return ok(); }

  const Status& status() const {
    static const Status kOk;
    return ok() ? kOk : std::get<Status>(storage_);
  }
  Status take_status() && { return ok() ? Status() : std::move(std::get<Status>(storage_)); }

  T& value() & { assert(ok()); return std::get<T>(storage_); }
  const T& value() const& { assert(ok()); return std::get<T>(storage_); }
  T&& value() && { assert(ok()); return std::get<T>(std::move(storage_)); }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }

 private:
  std::variant<T, Status> storage_;
};

}  // namespace motionmill

// Declares `lhs` from a Result expression, or returns its Status from the enclosing function.
#define MOTIONMILL_CONCAT_INNER_(a, b) a##b
#define MOTIONMILL_CONCAT_(a, b) MOTIONMILL_CONCAT_INNER_(a, b)
#define MOTIONMILL_ASSIGN_OR_RETURN(lhs, expr)                                   \
  auto MOTIONMILL_CONCAT_(motionmill_result_, __LINE__) = (expr);                \
  if (!MOTIONMILL_CONCAT_(motionmill_result_, __LINE__).ok())                    \
    return std::move(MOTIONMILL_CONCAT_(motionmill_result_, __LINE__)).take_status(); \
  lhs = std::move(MOTIONMILL_CONCAT_(motionmill_result_, __LINE__)).value()
