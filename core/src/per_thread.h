// Private to hair::core: per-thread scratch whose every failure is an exception.
#pragma once

#include <pthread.h>

#include <memory>
#include <new>

namespace hair::detail {

/// The calling thread's `T` (made on the thread's first call, destroyed when the thread ends),
/// one for each `Tag`. A `thread_local T` would do the same, but glibc registers its destructor
/// with an allocation it does not let fail: out of memory, the program aborts. Here every
/// failure is a std::bad_alloc.
template <class T, class Tag = T>
T& per_thread() {
  static const pthread_key_t key = [] {
    pthread_key_t made;
    if (pthread_key_create(&made, [](void* p) { delete static_cast<T*>(p); }) != 0) {
      throw std::bad_alloc();
    }
    return made;
  }();
  if (void* p = pthread_getspecific(key)) return *static_cast<T*>(p);
  auto made = std::make_unique<T>();
  if (pthread_setspecific(key, made.get()) != 0) throw std::bad_alloc();
  return *made.release();
}

}  // namespace hair::detail
