#include "report/page_figures.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fmt/format.h>
#include <limits>
#include <unordered_set>

namespace maam {
namespace {

constexpr double kLeft = 64.0, kRight = 16.0, kTop = 16.0;
constexpr const char* kOutOfBand = "#d62728";

std::string svg_open(const char* id, int width, double height) {
  return fmt::format("<svg id=\"{}\" xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 {} {:.0f}\" width=\"{}\" "
                     "height=\"{:.0f}\" font-family=\"sans-serif\" font-size=\"11\">\n",
                     id, width, height, width, height);
}

//! Ticks for a linear axis over [lo, hi]: steps of 1, 2 or 5 times a power of ten, about `count`.
std::vector<double> linear_ticks(double lo, double hi, int count) {
  std::vector<double> ticks;
  if (!(hi > lo)) return {lo};
  const double raw = (hi - lo) / count;
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  double step = power;
  for (double f : {1.0, 2.0, 5.0, 10.0})
    if (f * power >= raw) {
      step = f * power;
      break;
    }
  for (double t = std::ceil(lo / step) * step; t <= hi + 1e-9 * step; t += step) ticks.push_back(std::abs(t) < 1e-12 * step ? 0.0 : t);
  return ticks;
}

//! A linear axis' tick: whole numbers in full (no 1e+06), others as short as they go.
std::string tick_text(double v) {
  if (std::abs(v) < 1e15 && v == std::round(v)) return fmt::format("{:.0f}", v);
  return fmt::format("{:g}", v);
}

//! A log axis' tick at a power of ten: in full from 0.001 to 10000, else 10 with a raised exponent.
std::string decade_text(int exponent) {
  if (exponent >= -3 && exponent <= 4) return fmt::format("{:g}", std::pow(10.0, exponent));
  return fmt::format("10<tspan dy=\"-5\" font-size=\"8\">{}</tspan>", exponent);
}

//! Log scale over [10^lo, 10^hi] onto [a, b] (pixels; a is where 10^lo goes).
struct LogScale {
  double lo, hi, a, b;
  double operator()(double v) const {
    const double l = v > 0.0 ? std::clamp(std::log10(v), lo, hi) : lo;
    return a + (l - lo) / (hi - lo) * (b - a);
  }
};

struct LinearScale {
  double lo, hi, a, b;
  double operator()(double v) const { return a + (v - lo) / (hi - lo) * (b - a); }
};

//! Decades the tip-speed plots span: the band and every positive speed, with some room.
std::pair<double, double> speed_decades(const std::vector<const StrategySeries*>& series, TipSpeedBand band) {
  double lo = band.min_mm_s, hi = band.max_mm_s;
  for (const StrategySeries* s : series)
    for (double v : s->tip_speed_mm_s)
      if (v > 0.0 && std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  return {std::max(-4.0, std::floor(std::log10(lo / 1.2))), std::ceil(std::log10(hi * 1.2))};
}

//! Horizontal grid lines with labels at the left of the plot area.
void log_y_axis(std::string& svg, const LogScale& y, double x0, double x1, const char* unit) {
  for (int d = int(y.lo); d <= int(y.hi); ++d) {
    const double v = std::pow(10.0, d);
    const double py = y(v);
    svg += fmt::format("<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"#e3e3e3\"/>"
                       "<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"end\">{}</text>\n",
                       x0, py, x1, py, x0 - 4, py + 4, decade_text(d));
  }
  svg += fmt::format("<text transform=\"translate(14 {:.1f}) rotate(-90)\" text-anchor=\"middle\">{}</text>\n",
                     (y.a + y.b) / 2, unit);
}

//! Ticks along the print under a plot: segment indices.
void print_x_axis(std::string& svg, std::size_t n, const LinearScale& x, double y, const char* label) {
  for (double t : linear_ticks(0.0, double(n), 8))
    svg += fmt::format("<line x1=\"{0:.1f}\" y1=\"{1:.1f}\" x2=\"{0:.1f}\" y2=\"{2:.1f}\" stroke=\"#888\"/>"
                       "<text x=\"{0:.1f}\" y=\"{3:.1f}\" text-anchor=\"middle\">{4}</text>\n",
                       x(t), y, y + 4, y + 15, tick_text(t));
  svg += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\">{}</text>\n", (x.a + x.b) / 2, y + 29, label);
}

//! The envelope of `values` over `columns` pixel columns as one zig-zag path: each column's
//! vertical extent, joined to the next, so every sample's value lies on the drawn line.
template <class Y>
std::string envelope_path(const std::vector<EnvelopeColumn>& cols, double x0, double w, const Y& y) {
  std::string d;
  const double m = double(cols.size());
  for (std::size_t c = 0; c < cols.size(); ++c) {
    const double x = x0 + (double(c) + 0.5) * w / m;
    d += fmt::format("{}{:.1f} {:.1f}L{:.1f} {:.1f}", c == 0 ? "M" : "L", x, y(cols[c].max), x, y(cols[c].min));
  }
  return d;
}

//! Runs of consecutive columns for which `on(c)` holds, as [first, last] pairs.
template <class On>
std::vector<std::pair<std::size_t, std::size_t>> column_runs(std::size_t m, const On& on) {
  std::vector<std::pair<std::size_t, std::size_t>> runs;
  for (std::size_t c = 0; c < m; ++c) {
    if (!on(c)) continue;
    if (!runs.empty() && runs.back().second + 1 == c) runs.back().second = c;
    else runs.push_back({c, c});
  }
  return runs;
}

std::size_t plot_columns(double w) { return std::size_t(std::max(1.0, std::floor(w))); }

}  // namespace

std::string tip_speed_svg(const std::vector<const StrategySeries*>& series, TipSpeedBand band, int width_px) {
  const double w = double(width_px) - kLeft - kRight, h = 240.0;
  const double strip_top = kTop + h + 6.0, strip_h = 10.0;
  const double axis_y = strip_top + strip_h * double(series.size()) + 4.0;
  const double height = axis_y + 36.0;
  const auto [lo, hi] = speed_decades(series, band);
  const LogScale y{lo, hi, kTop + h, kTop};
  std::size_t n = 0;
  for (const StrategySeries* s : series) n = std::max(n, s->tip_speed_mm_s.size());
  const LinearScale x{0.0, double(std::max<std::size_t>(n, 1)), kLeft, kLeft + w};

  std::string svg = svg_open("svg-tip-speed", width_px, height);
  svg += fmt::format("<rect id=\"tip-speed-band\" x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\" fill=\"{}\"/>\n",
                     kLeft, y(band.max_mm_s), w, y(band.min_mm_s) - y(band.max_mm_s), kBandFill);
  log_y_axis(svg, y, kLeft, kLeft + w, "tip speed [mm/s]");
  for (double v : {band.min_mm_s, band.max_mm_s})
    svg += fmt::format("<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"#2e7d32\" "
                       "stroke-dasharray=\"5 3\"/>\n",
                       kLeft, y(v), kLeft + w, y(v));
  const std::size_t columns = plot_columns(w);
  // The first series is drawn last, over the others; its strip stays the first.
  for (std::size_t k = series.size(); k-- > 0;) {
    const StrategySeries& s = *series[k];
    const std::vector<EnvelopeColumn> cols = column_envelope(s.tip_speed_mm_s, columns, s.sides);
    std::size_t below = 0, above = 0;
    for (const EnvelopeColumn& c : cols) below += c.below, above += c.above;
    const double sw = n ? w * double(s.tip_speed_mm_s.size()) / double(n) : w;
    svg += fmt::format("<g id=\"tip-speed-{}\" data-segments=\"{}\" data-below=\"{}\" data-above=\"{}\">\n", s.id,
                       s.tip_speed_mm_s.size(), below, above);
    svg += fmt::format("<path d=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"1.2\" stroke-linejoin=\"round\"/>\n",
                       envelope_path(cols, kLeft, sw, y), s.colour);
    // Every column holding a segment outside the band gets a mark of at least 1.5 px, however
    // close to the band the segment is.
    const double sy = strip_top + strip_h * double(k);
    const double m = double(cols.size());
    std::string d;
    for (const auto& [a, b] : column_runs(cols.size(), [&](std::size_t c) { return cols[c].below + cols[c].above > 0; })) {
      const double xa = kLeft + double(a) * sw / m, xb = kLeft + double(b + 1) * sw / m;
      d += fmt::format("M{:.1f} {:.1f}h{:.1f}v{:.1f}h{:.1f}z", xa, sy + 1, std::max(1.5, xb - xa), strip_h - 2,
                       -std::max(1.5, xb - xa));
    }
    svg += fmt::format("<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\" fill=\"#f4f4f4\"/>"
                       "<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"end\" font-size=\"9\">{}</text>\n",
                       kLeft, sy, w, strip_h - 1, kLeft - 4, sy + 8, s.id);
    if (!d.empty()) svg += fmt::format("<path class=\"out-of-band\" d=\"{}\" fill=\"{}\"/>\n", d, kOutOfBand);
    svg += "</g>\n";
  }
  svg += fmt::format("<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\" fill=\"none\" stroke=\"#888\"/>\n",
                     kLeft, kTop, w, h);
  print_x_axis(svg, n, x, axis_y, "extruding segment, in print order");
  svg += "</svg>\n";
  return svg;
}

std::string rotary_axes_svg(const std::array<char, 2>& letters, const StrategySeries& planned,
                            const StrategySeries* baseline, const SegmentMarks& marks, int width_px) {
  const double w = double(width_px) - kLeft - kRight, panel_h = 150.0, gap = 22.0;
  const double axis_y = kTop + 2 * panel_h + gap + 4.0;
  const double height = axis_y + 36.0;
  const std::size_t n = planned.rotary_deg.size();
  const std::size_t columns = plot_columns(w);
  const std::size_t m = std::min(columns, n);
  const LinearScale x{0.0, double(std::max<std::size_t>(n, 1)), kLeft, kLeft + w};
  std::string svg = svg_open("svg-rotary-axes", width_px, height);

  // Singular runs and flips per pixel column: a column holding any is shaded, the deeper the more
  // of its segments are singular, so a dense print does not look singular throughout.
  std::vector<std::size_t> in_column(m, 0), singular(m, 0), flip(m, 0);
  if (marks.singular.size() == n)
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t c = envelope_column(i, columns, n);
      ++in_column[c];
      singular[c] += marks.singular[i] != SegmentMarks::none;
      flip[c] += marks.singular[i] == SegmentMarks::flip;
    }
  // Opacity levels 1..8 of a share; 0 for none.
  auto level = [&](const std::vector<std::size_t>& count, std::size_t c) {
    return count[c] == 0 ? 0 : 1 + int(std::floor(7.0 * double(count[c]) / double(in_column[c])));
  };
  auto shading = [&](const std::vector<std::size_t>& count, double top, double band_h, const char* fill, const char* cls) {
    std::string out;
    for (int l = 1; l <= 8; ++l) {
      std::string d;
      for (const auto& [a, b] : column_runs(m, [&](std::size_t c) { return level(count, c) == l; }))
        d += fmt::format("M{:.1f} {:.1f}h{:.1f}v{:.1f}h{:.1f}z", kLeft + double(a) * w / double(m), top,
                         double(b + 1 - a) * w / double(m), band_h, -double(b + 1 - a) * w / double(m));
      if (!d.empty())
        out += fmt::format("<path class=\"{}\" d=\"{}\" fill=\"{}\" fill-opacity=\"{:.3f}\"/>\n", cls, d, fill,
                           0.3 + 0.7 * (l - 1) / 7.0);
    }
    return out;
  };
  for (int p = 0; p < 2; ++p) {
    const double top = kTop + p * (panel_h + gap);
    svg += shading(singular, top, panel_h, kSingularFill, "singular");
    svg += shading(flip, top, 7.0, kFlipFill, "flip");
    // The planned series' range; the comparison's too unless it is far wider (a winding C), then
    // the comparison is clipped to the plan's.
    auto range = [&](const StrategySeries* s) {
      std::pair<double, double> r{std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
      if (s)
        for (const auto& q : s->rotary_deg) r.first = std::min(r.first, q[std::size_t(p)]), r.second = std::max(r.second, q[std::size_t(p)]);
      return r;
    };
    auto [lo, hi] = range(&planned);
    const auto [blo, bhi] = range(baseline);
    const bool clipped = bhi >= blo && (bhi - blo) > 3.0 * std::max(hi - lo, 1.0);
    if (!clipped && bhi >= blo) lo = std::min(lo, blo), hi = std::max(hi, bhi);
    if (!(hi >= lo)) lo = -1.0, hi = 1.0;
    const double pad = std::max(1.0, 0.06 * (hi - lo));
    lo -= pad, hi += pad;
    const LinearScale y{lo, hi, top + panel_h, top};
    for (double t : linear_ticks(lo, hi, 5))
      svg += fmt::format("<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"#e3e3e3\"/>"
                         "<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"end\">{}</text>\n",
                         kLeft, y(t), kLeft + w, y(t), kLeft - 4, y(t) + 4, tick_text(t));
    svg += fmt::format("<text transform=\"translate(14 {:.1f}) rotate(-90)\" text-anchor=\"middle\">{} [deg]</text>\n",
                       top + panel_h / 2, letters[std::size_t(p)]);
    svg += fmt::format("<clipPath id=\"rotary-clip-{0}\"><rect x=\"{1:.1f}\" y=\"{2:.1f}\" width=\"{3:.1f}\" "
                       "height=\"{4:.1f}\"/></clipPath>\n",
                       p, kLeft, top, w, panel_h);
    for (const StrategySeries* s : {baseline, &planned}) {
      if (!s || s->rotary_deg.empty()) continue;
      std::vector<double> v(s->rotary_deg.size());
      for (std::size_t i = 0; i < v.size(); ++i) v[i] = s->rotary_deg[i][std::size_t(p)];
      const double sw = n ? w * double(v.size()) / double(n) : w;
      const bool main = s == &planned;
      svg += fmt::format("<path id=\"rotary-{}-{}\" clip-path=\"url(#rotary-clip-{})\" d=\"{}\" fill=\"none\" "
                         "stroke=\"{}\" stroke-width=\"{}\" stroke-linejoin=\"round\"/>\n",
                         letters[std::size_t(p)], s->id, p, envelope_path(column_envelope(v, columns), kLeft, sw, y),
                         main ? s->colour : "#a8a8a8", main ? "1.3" : "0.9");
    }
    if (clipped)
      svg += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"end\" fill=\"#777\">baseline clipped to the "
                         "planned range</text>\n",
                         kLeft + w - 6, top + panel_h - 6);
    svg += fmt::format("<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\" fill=\"none\" stroke=\"#888\"/>\n",
                       kLeft, top, w, panel_h);
  }
  // Breaks across both panels, one line per pixel.
  std::string d;
  std::unordered_set<long> drawn;
  for (std::size_t b : marks.breaks_after) {
    const double px = std::round(x(double(b + 1)) * 2.0) / 2.0;
    if (!drawn.insert(long(px * 2.0)).second) continue;
    d += fmt::format("M{:.1f} {:.1f}V{:.1f}", px, kTop, kTop + 2 * panel_h + gap);
  }
  if (!d.empty())
    svg += fmt::format("<path class=\"breaks\" d=\"{}\" stroke=\"{}\" stroke-width=\"1\" stroke-dasharray=\"3 2\"/>\n", d,
                       kBreakColour);
  print_x_axis(svg, n, x, axis_y, "extruding segment, in print order");
  svg += "</svg>\n";
  return svg;
}

std::string speed_histogram_svg(const std::vector<const StrategySeries*>& series, TipSpeedBand band, int width_px) {
  const double w = double(width_px) - kLeft - kRight, h = 200.0;
  const double height = kTop + h + 40.0;
  const auto [lo, hi] = speed_decades(series, band);
  const int bins = int(std::lround((hi - lo) * 12.0));
  const LogScale x{lo, hi, kLeft, kLeft + w};
  std::vector<std::vector<std::size_t>> counts(series.size(), std::vector<std::size_t>(std::size_t(bins), 0));
  std::size_t most = 1;
  for (std::size_t k = 0; k < series.size(); ++k) {
    for (double v : series[k]->tip_speed_mm_s) {
      const double l = v > 0.0 ? std::clamp(std::log10(v), lo, hi) : lo;
      const int b = std::clamp(int(std::floor((l - lo) / (hi - lo) * bins)), 0, bins - 1);
      most = std::max(most, ++counts[k][std::size_t(b)]);
    }
  }
  const LogScale y{std::log10(0.6), std::ceil(std::log10(double(most) * 1.5)), kTop + h, kTop};
  std::string svg = svg_open("svg-speed-histogram", width_px, height);
  svg += fmt::format("<rect id=\"histogram-band\" x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\" fill=\"{}\"/>\n",
                     x(band.min_mm_s), kTop, x(band.max_mm_s) - x(band.min_mm_s), h, kBandFill);
  for (int d = 0; d <= int(y.hi); ++d) {
    const double py = y(std::pow(10.0, d));
    svg += fmt::format("<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"#e3e3e3\"/>"
                       "<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"end\">{}</text>\n",
                       kLeft, py, kLeft + w, py, kLeft - 4, py + 4, decade_text(d));
  }
  svg += fmt::format("<text transform=\"translate(14 {:.1f}) rotate(-90)\" text-anchor=\"middle\">segments</text>\n",
                     kTop + h / 2);
  const double bin_w = w / bins, bar_w = bin_w / double(std::max<std::size_t>(series.size(), 1));
  for (std::size_t k = 0; k < series.size(); ++k) {
    std::string d;
    for (int b = 0; b < bins; ++b) {
      const std::size_t c = counts[k][std::size_t(b)];
      if (c == 0) continue;
      const double xa = kLeft + b * bin_w + double(k) * bar_w, top = y(double(c));
      d += fmt::format("M{:.1f} {:.1f}h{:.1f}V{:.1f}h{:.1f}z", xa, kTop + h, bar_w, top, -bar_w);
    }
    svg += fmt::format("<path id=\"histogram-{}\" d=\"{}\" fill=\"{}\"/>\n", series[k]->id, d, series[k]->colour);
  }
  for (int d = int(lo); d <= int(hi); ++d)
    svg += fmt::format("<line x1=\"{0:.1f}\" y1=\"{1:.1f}\" x2=\"{0:.1f}\" y2=\"{2:.1f}\" stroke=\"#888\"/>"
                       "<text x=\"{0:.1f}\" y=\"{3:.1f}\" text-anchor=\"middle\">{4}</text>\n",
                       x(std::pow(10.0, d)), kTop + h, kTop + h + 4, kTop + h + 15, decade_text(d));
  svg += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\">tip speed [mm/s]</text>\n", kLeft + w / 2,
                     kTop + h + 32);
  svg += fmt::format("<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\" fill=\"none\" stroke=\"#888\"/>\n",
                     kLeft, kTop, w, h);
  svg += "</svg>\n";
  return svg;
}

namespace {

//! Appends an integer to a path, with a space only where the two would run together.
void path_number(std::string& d, long v) {
  if (v >= 0 && !d.empty() && (std::isdigit(static_cast<unsigned char>(d.back())) != 0)) d += ' ';
  d += std::to_string(v);
}

//! One orthographic view of the part: the part's `right` and `up` coordinates onto a panel,
//! in half-pixel units (the panel's group is drawn at scale 0.5).
struct ViewPanel {
  int right = 0, up = 1;
  double left_px = 0, top_px = 0, width_px = 0, height_px = 0, scale = 1;  //!< px per mm
  Vec3 lo = Vec3::Zero();

  long hx(const Vec3& p) const { return std::lround(2.0 * (left_px + (p[right] - lo[right]) * scale)); }
  long hy(const Vec3& p) const { return std::lround(2.0 * (top_px + height_px - (p[up] - lo[up]) * scale)); }
};

int tilt_bin(const Vec3& axis) {
  const double tilt_deg = rad_to_deg(std::acos(std::clamp(axis.normalized().z(), -1.0, 1.0)));
  const auto above = std::upper_bound(kTiltEdgesDeg.begin(), kTiltEdgesDeg.end(), tilt_deg);
  return std::max(0, int(above - kTiltEdgesDeg.begin()) - 1);
}

//! The panel's lines, one path per tilt bin, and its marks.
std::string draw_panel(const ViewPanel& v, const std::vector<ExecutedSegment>& segments, const SegmentMarks& marks,
                       const std::vector<Vec3>& not_printed_mm) {
  const long gw = long(std::ceil(v.width_px)) + 2, gh = long(std::ceil(v.height_px)) + 2;
  const long gx0 = long(std::floor(v.left_px)), gy0 = long(std::floor(v.top_px));
  std::vector<std::uint16_t> drawn(std::size_t(gw * gh), 0);  // per pixel: the bins drawn there
  auto cell = [&](long hx, long hy) -> std::uint16_t& {
    const long cx = std::clamp(hx / 2 - gx0, 0L, gw - 1), cy = std::clamp(hy / 2 - gy0, 0L, gh - 1);
    return drawn[std::size_t(cy * gw + cx)];
  };
  struct BinPath {
    std::string d;
    long x = std::numeric_limits<long>::min(), y = 0;
  };
  std::vector<BinPath> paths(kTiltColours.size());
  for (const ExecutedSegment& s : segments) {
    const long ax = v.hx(s.from_mm), ay = v.hy(s.from_mm), bx = v.hx(s.to_mm), by = v.hy(s.to_mm);
    if (ax == bx && ay == by) continue;  // within half a pixel: its neighbours draw the line
    const int bin = tilt_bin(s.axis_to);
    const std::uint16_t bit = std::uint16_t(1u << bin);
    const long steps = std::max(std::abs(bx - ax), std::abs(by - ay));
    if (steps <= 4 && (cell(ax, ay) & bit) && (cell(bx, by) & bit) && (cell((ax + bx) / 2, (ay + by) / 2) & bit))
      continue;  // a short stroke over pixels already drawn in its colour
    for (long k = 0; k <= steps; k += 2) cell(ax + (bx - ax) * k / steps, ay + (by - ay) * k / steps) |= bit;
    cell(bx, by) |= bit;
    BinPath& p = paths[std::size_t(bin)];
    if (p.x != ax || p.y != ay) {
      p.d += 'M';
      path_number(p.d, ax);
      path_number(p.d, ay);
      p.d += 'l';
    }
    path_number(p.d, bx - ax);
    path_number(p.d, by - ay);
    p.x = bx, p.y = by;
  }
  std::string svg = "<g transform=\"scale(0.5)\" fill=\"none\" stroke-width=\"2\" stroke-linecap=\"round\" stroke-linejoin=\"round\">\n";
  for (std::size_t b = 0; b < paths.size(); ++b)
    if (!paths[b].d.empty()) svg += fmt::format("<path class=\"tilt-{}\" stroke=\"{}\" d=\"{}\"/>\n", b, kTiltColours[b], paths[b].d);

  // Marks, one per cell of their grid: singular waypoints on a coarse grid (they come in runs),
  // the rare events on a fine one so that each stays visible.
  auto marks_path = [&](const std::vector<Vec3>& at, long grid_hpx, const char* shape) {
    std::unordered_set<std::int64_t> cells;
    std::string d;
    for (const Vec3& p : at) {
      const long x = v.hx(p), y = v.hy(p);
      if (!cells.insert((std::int64_t(x / grid_hpx) << 32) ^ std::int64_t(y / grid_hpx)).second) continue;
      d += 'M';
      path_number(d, x);
      path_number(d, y);
      d += shape;
    }
    return d;
  };
  std::vector<Vec3> singular, breaks, variants, unavoidable;
  for (std::size_t i = 0; i < marks.singular.size() && i < segments.size(); ++i)
    if (marks.singular[i] != SegmentMarks::none) singular.push_back(segments[i].to_mm);
  for (std::size_t i : marks.breaks_after) if (i < segments.size()) breaks.push_back(segments[i].to_mm);
  for (std::size_t i : marks.variants) if (i < segments.size()) variants.push_back(segments[i].to_mm);
  for (std::size_t i : marks.unavoidable) if (i < segments.size()) unavoidable.push_back(segments[i].to_mm);
  const std::string dots = marks_path(singular, 10, "m-2-2h4v4h-4z");
  if (!dots.empty()) svg += fmt::format("<path class=\"mark-singular\" d=\"{}\" fill=\"#d0208a\" stroke=\"none\"/>\n", dots);
  const std::string rings = marks_path(breaks, 3, "m-8 0a8 8 0 1 0 16 0a8 8 0 1 0-16 0");
  if (!rings.empty()) svg += fmt::format("<path class=\"mark-break\" d=\"{}\" stroke=\"{}\" stroke-width=\"3\"/>\n", rings, kBreakColour);
  const std::string diamonds = marks_path(variants, 3, "m0-9l9 9-9 9-9-9z");
  if (!diamonds.empty()) svg += fmt::format("<path class=\"mark-variant\" d=\"{}\" stroke=\"#e67e22\" stroke-width=\"3\"/>\n", diamonds);
  const std::string triangles = marks_path(unavoidable, 3, "m0-9l8 14h-16z");
  if (!triangles.empty()) svg += fmt::format("<path class=\"mark-unavoidable\" d=\"{}\" fill=\"#000\" stroke=\"none\"/>\n", triangles);
  const std::string crosses = marks_path(not_printed_mm, 3, "m-7-7l14 14m0-14l-14 14");
  if (!crosses.empty()) svg += fmt::format("<path class=\"mark-not-printed\" d=\"{}\" stroke=\"#000\" stroke-width=\"3\"/>\n", crosses);
  svg += "</g>\n";
  return svg;
}

//! A round length for a scale bar about a fifth of `extent_mm`.
double scale_bar_mm(double extent_mm) {
  const double raw = std::max(extent_mm / 5.0, 1e-3);
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  for (double f : {5.0, 2.0, 1.0})
    if (f * power <= raw) return f * power;
  return power;
}

}  // namespace

std::string toolpath_views_svg(const std::vector<ExecutedSegment>& segments, const SegmentMarks& marks,
                               const std::vector<Vec3>& not_printed_mm, int width_px) {
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const ExecutedSegment& s : segments) lo = lo.cwiseMin(s.from_mm).cwiseMin(s.to_mm), hi = hi.cwiseMax(s.from_mm).cwiseMax(s.to_mm);
  for (const Vec3& p : not_printed_mm) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  if (!(hi.x() >= lo.x())) lo = Vec3::Zero(), hi = Vec3::Ones();
  const Vec3 size = (hi - lo).cwiseMax(Vec3::Constant(1.0));
  const double gap = 24.0, title_h = 20.0, bar_h = 22.0;
  const double panel_w = (double(width_px) - 3 * gap) / 2;
  // One scale for both views, so lengths compare across them; no panel taller than it is wide.
  const double scale = std::min({panel_w / size.x(), panel_w / size.y(), panel_w / size.z()});
  ViewPanel top, front;
  top.right = 0, top.up = 1, front.right = 0, front.up = 2;
  for (ViewPanel* v : {&top, &front}) {
    v->scale = scale;
    v->lo = lo;
    v->width_px = size.x() * scale;
    v->height_px = size[v->up] * scale;
    v->top_px = title_h;
  }
  top.left_px = gap;
  front.left_px = 2 * gap + panel_w;
  const double height = title_h + std::max(top.height_px, front.height_px) + bar_h + 8;
  std::string svg = svg_open("svg-toolpaths", width_px, height);
  const double bar_mm = scale_bar_mm(std::max(size.x(), size.z()));
  for (const ViewPanel* v : {&top, &front}) {
    const bool is_top = v == &top;
    svg += fmt::format("<text x=\"{:.1f}\" y=\"13\">{}</text>\n", v->left_px,
                       is_top ? "top (X right, Y up, looking down the part's -Z)" : "front (X right, Z up, looking along the part's +Y)");
    svg += fmt::format("<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\" fill=\"#fbfbfb\" stroke=\"#d0d0d0\"/>\n",
                       v->left_px - 4, v->top_px - 4, v->width_px + 8, v->height_px + 8);
    svg += draw_panel(*v, segments, marks, not_printed_mm);
    const double by = v->top_px + v->height_px + 16;
    svg += fmt::format("<path d=\"M{0:.1f} {1:.1f}h{2:.1f}M{0:.1f} {3:.1f}v6M{4:.1f} {3:.1f}v6\" stroke=\"#333\"/>"
                       "<text x=\"{5:.1f}\" y=\"{6:.1f}\">{7:g} mm</text>\n",
                       v->left_px, by, bar_mm * scale, by - 3, v->left_px + bar_mm * scale, v->left_px + bar_mm * scale + 6,
                       by + 4, bar_mm);
  }
  svg += "</svg>\n";
  return svg;
}

}  // namespace maam
