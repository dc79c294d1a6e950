#include "maam/report/column_envelope.hpp"

#include <algorithm>
#include <stdexcept>

namespace maam {

std::vector<EnvelopeColumn> column_envelope(std::span<const double> values, std::size_t columns,
                                            std::span<const BandSide> sides) {
  if (!sides.empty() && sides.size() != values.size())
    throw std::invalid_argument("column_envelope: one band side per sample, or none");
  const std::size_t n = values.size();
  const std::size_t m = std::min(columns, n);
  std::vector<EnvelopeColumn> out;
  out.reserve(m);
  for (std::size_t c = 0; c < m; ++c) {
    // Integer bounds: no sample is lost or counted twice to rounding, whatever n and m.
    const std::size_t begin = c * n / m, end = (c + 1) * n / m;
    EnvelopeColumn col;
    col.first = begin;
    col.count = end - begin;
    col.min = col.max = values[begin];
    for (std::size_t i = begin; i < end; ++i) {
      col.min = std::min(col.min, values[i]);
      col.max = std::max(col.max, values[i]);
      if (!sides.empty()) {
        if (sides[i] == BandSide::below) ++col.below;
        if (sides[i] == BandSide::above) ++col.above;
      }
    }
    col.last = values[end - 1];
    out.push_back(col);
  }
  return out;
}

std::size_t envelope_column(std::size_t i, std::size_t columns, std::size_t n) {
  const std::size_t m = std::min(columns, n);
  if (m == 0 || i >= n) throw std::out_of_range("envelope_column: no such sample");
  // Column c starts at c n / m: the last start at or before i.
  std::size_t c = std::min(m - 1, i * m / n);
  while (c + 1 < m && (c + 1) * n / m <= i) ++c;
  while (c * n / m > i) --c;
  return c;
}

}  // namespace maam
