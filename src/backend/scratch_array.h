#pragma once
// Per-query state resized every frame: elements are left uninitialised (the
// caller writes each before reading it) and memory is kept, with room to
// grow, so a new source costs no zeroing of megabytes nor fresh pages.
// Cache-line aligned, so fixed-size per-query records start on a line.
#include <cstddef>
#include <memory>
#include <new>
#include <type_traits>

namespace fpps {

template <typename T>
class ScratchArray {
  static_assert(std::is_trivially_default_constructible_v<T>, "elements are left uninitialised");

 public:
  void resize(std::size_t n) {
    if (n > capacity_) {
      capacity_ = n + n / 2;
      data_.reset(static_cast<T*>(::operator new[](capacity_ * sizeof(T), kAlignment)));  // no zeroing
    }
    size_ = n;
  }
  std::size_t size() const { return size_; }
  T* data() { return data_.get(); }
  const T* data() const { return data_.get(); }
  T& operator[](std::size_t i) { return data_[i]; }

 private:
  static constexpr std::align_val_t kAlignment{64};
  struct Release {
    void operator()(T* p) const { ::operator delete[](p, kAlignment); }
  };
  std::unique_ptr<T[], Release> data_;
  std::size_t size_ = 0, capacity_ = 0;
};

}  // namespace fpps
