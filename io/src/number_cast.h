/// \file
/// Converting a real number read from a file into an integer. C++ leaves the conversion of a
/// value outside the integer's range undefined (and the result would be a wrong number), so
/// readers ask first.
#pragma once

#include <cmath>
#include <limits>

namespace hair::io {

/// Whether `v` converts to the integer type T: its integer part lies in T's range (NaN does not).
template <class T>
bool fits_integer(double v) {
  const double low = static_cast<double>(std::numeric_limits<T>::min());
  const double high = std::ldexp(1.0, std::numeric_limits<T>::digits);
  return v >= low && v < high;
}

}  // namespace hair::io
