#pragma once
// A minimal streaming JSON writer for run reports (objects, arrays, strings, numbers).
// Non-finite numbers are written as null, strings are escaped per RFC 8259.

#include <string>
#include <string_view>
#include <vector>

namespace motionmill::cli {

class JsonWriter {
 public:
  JsonWriter& begin_object();
  JsonWriter& end_object();
  JsonWriter& begin_array();
  JsonWriter& end_array();
  JsonWriter& key(std::string_view name);
  JsonWriter& value(std::string_view text);
  JsonWriter& value(const char* text) { return value(std::string_view(text)); }
  JsonWriter& value(double number);
  JsonWriter& value(long long number);
  JsonWriter& value(int number) { return value(static_cast<long long>(number)); }
  JsonWriter& value(size_t number) { return value(static_cast<long long>(number)); }
  JsonWriter& value(bool flag);
  const std::string& str() const { return out_; }

 private:
  void separate();
  std::string out_;
  std::vector<bool> first_;  // per open container: no element written yet
  bool after_key_ = false;
};

}  // namespace motionmill::cli
