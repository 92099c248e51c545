#pragma once
// Errors are values: a Result holds either a value or a one-line reason.
#include <optional>
#include <string>
#include <utility>

namespace gatsbi::sitl {

template <class T>
class Result {
 public:
  static Result success(T value) {
    Result r;
    r.value_.emplace(std::move(value));
    return r;
  }
  static Result failure(std::string reason) {
    Result r;
    r.error_ = std::move(reason);
    if (r.error_.empty()) r.error_ = "unspecified error";
    return r;
  }
  bool ok() const { return value_.has_value(); }
  explicit operator bool() const { return ok(); }
  const std::string& error() const { return error_; }
  T& value() { return *value_; }
  const T& value() const { return *value_; }
  T& operator*() { return *value_; }
  const T& operator*() const { return *value_; }
  T* operator->() { return &*value_; }
  const T* operator->() const { return &*value_; }

 private:
  Result() = default;
  std::optional<T> value_;
  std::string error_;
};

}  // namespace gatsbi::sitl
