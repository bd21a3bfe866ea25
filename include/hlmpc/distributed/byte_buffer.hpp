/// @file
/// Plain byte buffers for what ranks send each other: trivially copyable values written and read
/// back in the same order (the ranks run the same binary, so no byte-order conversion).
#pragma once

#include <Eigen/Core>

#include <cstring>
#include <stdexcept>
#include <type_traits>
#include <vector>

namespace hlmpc::distributed {

/// Appends values to a byte vector.
class ByteWriter {
 public:
  /// A trivially copyable value.
  template <class T>
  requires std::is_trivially_copyable_v<T>
  void put(const T& v) {
    const auto* p = reinterpret_cast<const char*>(&v);
    bytes_.insert(bytes_.end(), p, p + sizeof(T));
  }
  /// A length-prefixed sequence of doubles.
  void put(const std::vector<double>& v) {
    put(static_cast<std::uint64_t>(v.size()));
    for (double x : v) put(x);
  }
  /// A length-prefixed vector.
  void put(const Eigen::VectorXd& v) {
    put(static_cast<std::uint64_t>(v.size()));
    for (Eigen::Index i = 0; i < v.size(); ++i) put(v(i));
  }
  /// The bytes written so far.
  std::vector<char>& bytes() { return bytes_; }

 private:
  std::vector<char> bytes_;
};

/// Reads values back in the order they were written; throws std::runtime_error past the end.
class ByteReader {
 public:
  /// Reads from `size` bytes at `data` (not owned).
  ByteReader(const char* data, std::size_t size) : data_(data), size_(size) {}
  /// A trivially copyable value.
  template <class T>
  requires std::is_trivially_copyable_v<T> T get() {
    if (size_ - at_ < sizeof(T)) throw std::runtime_error("distributed: a message is truncated");
    T v;
    std::memcpy(&v, data_ + at_, sizeof(T));
    at_ += sizeof(T);
    return v;
  }
  /// A length-prefixed sequence of doubles.
  std::vector<double> doubles() {
    std::vector<double> v(get<std::uint64_t>());
    for (double& x : v) x = get<double>();
    return v;
  }
  /// A length-prefixed vector.
  Eigen::VectorXd vector() {
    Eigen::VectorXd v(static_cast<Eigen::Index>(get<std::uint64_t>()));
    for (Eigen::Index i = 0; i < v.size(); ++i) v(i) = get<double>();
    return v;
  }
  /// Whether everything was read.
  bool done() const { return at_ == size_; }

 private:
  const char* data_;
  std::size_t size_;
  std::size_t at_ = 0;
};

}  // namespace hlmpc::distributed
