// Decimation for plots of long series: one column per pixel keeps the smallest and largest value
// of the samples that fall in it and how many of them lie outside the band, so a plot of a
// million segments draws a few hundred columns and still shows every excursion.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

namespace maam {

//! Where a sample lies against the band, as the G-code re-reader decided it.
enum class BandSide : signed char { below = -1, inside = 0, above = 1 };

struct EnvelopeColumn {
  std::size_t first = 0;                  //!< index of the column's first sample
  std::size_t count = 0;                  //!< samples in the column, at least 1
  double min = 0.0;                       //!< over the column's samples
  double max = 0.0;
  double last = 0.0;                      //!< the column's last sample (where the trace leaves it)
  std::size_t below = 0;                  //!< samples marked below the band
  std::size_t above = 0;                  //!< samples marked above it
};

//! Splits samples 0..n-1 into min(columns, n) runs of consecutive samples, column c holding
//! [c n / columns, (c + 1) n / columns), and keeps each run's envelope. `sides`, when given, has
//! one entry per sample; empty counts none outside. Every sample lands in exactly one column.
std::vector<EnvelopeColumn> column_envelope(std::span<const double> values, std::size_t columns,
                                            std::span<const BandSide> sides = {});

//! The column column_envelope(values of size n, columns) puts sample i in.
std::size_t envelope_column(std::size_t i, std::size_t columns, std::size_t n);

}  // namespace maam
