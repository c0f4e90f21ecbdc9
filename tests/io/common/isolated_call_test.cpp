// call_isolated (io/common/isolated_call.h): values and errors come back as they were, at
// any size; a child that crashes is an error naming the signal, and this process goes on;
// the child works on a copy of this process's memory.

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <stdexcept>
#include <string>

#include "io/common/isolated_call.h"

namespace motionmill::io {
namespace {

TEST(CallIsolated, ReturnsTheValue) {
  const Result<std::string> r = call_isolated([] { return Result<std::string>(std::string("clip0\0clip1", 11)); });
  ASSERT_TRUE(r.ok()) << r.status().to_string();
  EXPECT_EQ(*r, std::string("clip0\0clip1", 11));  // bytes, embedded NULs included
  const Result<std::string> empty = call_isolated([] { return Result<std::string>(std::string()); });
  ASSERT_TRUE(empty.ok());
  EXPECT_TRUE(empty->empty());
}

TEST(CallIsolated, ValuesLargerThanThePipeBuffer) {
  std::string big(3 << 20, '\0');
  for (size_t i = 0; i < big.size(); ++i) big[i] = static_cast<char>(i * 7919 % 251);
  const Result<std::string> r = call_isolated([&] { return Result<std::string>(big); });
  ASSERT_TRUE(r.ok()) << r.status().to_string();
  EXPECT_EQ(*r, big);
}

TEST(CallIsolated, ErrorsKeepTheirCodeAndMessage) {
  const Result<std::string> r =
      call_isolated([] { return Result<std::string>(error(ErrorCode::kHdf5, "cannot list group members")); });
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kHdf5);
  EXPECT_EQ(r.status().message(), "cannot list group members");
}

TEST(CallIsolated, ACrashIsAnErrorAndThisProcessGoesOn) {
  const Result<std::string> r = call_isolated([]() -> Result<std::string> { std::abort(); });
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kInternal);
  EXPECT_NE(r.status().message().find("crashed (signal 6"), std::string::npos) << r.status().to_string();
  // And again: nothing was left behind (a zombie, an open pipe) that breaks the next call.
  const Result<std::string> after = call_isolated([] { return Result<std::string>(std::string("ok")); });
  ASSERT_TRUE(after.ok());
  EXPECT_EQ(*after, "ok");
}

TEST(CallIsolated, TheChildWorksOnACopy) {
  int counter = 1;
  const Result<std::string> r = call_isolated([&] {
    counter = 99;
    return Result<std::string>(std::to_string(counter));
  });
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(*r, "99");
  EXPECT_EQ(counter, 1);
}

TEST(CallIsolated, AChildThatHangsIsStoppedAndIsAnError) {
  const Result<std::string> r = call_isolated(
      []() -> Result<std::string> {
        ::sleep(30);
        return std::string("late");
      },
      1);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("gave no answer in 1 s"), std::string::npos) << r.status().to_string();
}

TEST(CallIsolated, AnExceptionIsAnError) {
  const Result<std::string> r = call_isolated([]() -> Result<std::string> { throw std::runtime_error("boom"); });
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("boom"), std::string::npos);
}

}  // namespace
}  // namespace motionmill::io
