#include "maam/io/waypoint_reader.hpp"

#include <algorithm>
#include <atomic>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <thread>

#include "maam/error.hpp"

namespace maam {

namespace {

struct LayerFile {
  std::filesystem::path path;
  std::string name;     // stem, e.g. "100S"
  std::string digits;   // the number N without leading zeros ("" for zero)
  bool support = false;
};

//! "N.txt" or "NS.txt" with N all digits; anything else is not a layer file.
std::optional<LayerFile> layer_file(const std::filesystem::path& path) {
  if (path.extension() != ".txt") return std::nullopt;
  std::string stem = path.stem().string();
  LayerFile file{path, stem, {}, false};
  if (!stem.empty() && stem.back() == 'S') {
    file.support = true;
    stem.pop_back();
  }
  if (stem.empty() || !std::all_of(stem.begin(), stem.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return std::nullopt;
  const auto first = stem.find_first_not_of('0');
  file.digits = first == std::string::npos ? std::string() : stem.substr(first);
  return file;
}

//! Natural order: numeric value of N (compared as digit strings, so any length works), then name.
bool print_order(const LayerFile& a, const LayerFile& b) {
  if (a.digits.size() != b.digits.size()) return a.digits.size() < b.digits.size();
  if (a.digits != b.digits) return a.digits < b.digits;
  return a.name < b.name;
}

struct RawWaypoint {
  Vec3 position;
  Vec3 normal;
  std::uint32_t line = 0;
};

struct ParsedLayer {
  std::vector<RawWaypoint> waypoints;
  std::vector<SkippedWaypoint> skipped;
  std::size_t lines_read = 0;
  std::exception_ptr error;
};

std::string read_whole_file(const std::filesystem::path& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw InputError(path.string(), "cannot open the layer file; check its permissions");
  std::string text;
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (!ec) text.resize(static_cast<std::size_t>(size));
  std::size_t got = text.empty() ? 0 : std::fread(text.data(), 1, text.size(), f);
  text.resize(got);
  // The size may have been wrong (a file still being written): read whatever follows.
  char chunk[65536];
  for (std::size_t n; (n = std::fread(chunk, 1, sizeof chunk, f)) > 0;) text.append(chunk, n);
  const bool failed = std::ferror(f) != 0;
  std::fclose(f);
  if (failed) throw InputError(path.string(), "reading the layer file failed");
  return text;
}

constexpr const char* kColumnNames[6] = {"x", "y", "z", "nx", "ny", "nz"};

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

//! The whitespace-separated fields of one line, at most six; more throws naming the count.
struct LineFields {
  double v[6];
  int columns = 0;
  int bad_column = -1;                    //!< first non-finite field, if any
  std::string_view bad_text;
};

LineFields parse_fields(const char* p, const char* line_end, const std::string& file_name, std::uint32_t line) {
  const auto where = [&] { return file_name + ":" + std::to_string(line); };
  LineFields f;
  const char* q = p;
  while (true) {
    while (q < line_end && is_space(*q)) ++q;
    if (q >= line_end) break;
    const char* token_end = q;
    while (token_end < line_end && !is_space(*token_end)) ++token_end;
    if (f.columns == 6) {
      int total = 6;
      for (const char* r = q; r < line_end;) {
        while (r < line_end && is_space(*r)) ++r;
        if (r >= line_end) break;
        ++total;
        while (r < line_end && !is_space(*r)) ++r;
      }
      throw InputError(where(), "has " + std::to_string(total) +
                                    " columns, expected exactly 6 (x y z nx ny nz); remove the extra columns");
    }
    const char* number = (*q == '+' && token_end - q > 1) ? q + 1 : q;  // from_chars rejects a leading '+'
    double value = 0.0;
    const auto result = std::from_chars(number, token_end, value);
    if (result.ptr != token_end || (result.ec != std::errc() && result.ec != std::errc::result_out_of_range))
      throw InputError(where(), "column " + std::to_string(f.columns + 1) + " (" + kColumnNames[f.columns] + ") is '" +
                                    std::string(q, token_end) +
                                    "', not a number; write plain decimal numbers with a '.' point");
    if (result.ec == std::errc::result_out_of_range) {
      value = std::numeric_limits<double>::infinity();  // overflow: treated like inf below
    }
    if (!std::isfinite(value) && f.bad_column < 0) {
      f.bad_column = f.columns;
      f.bad_text = std::string_view(q, std::size_t(token_end - q));
    }
    f.v[f.columns++] = value;
    q = token_end;
  }
  return f;
}

//! One complete line as a waypoint in the part frame, or the reason it is skipped.
std::optional<std::string> to_waypoint(const LineFields& f, UpAxis up_axis, std::uint32_t line, RawWaypoint& out) {
  if (f.bad_column >= 0)
    return std::string("column ") + std::to_string(f.bad_column + 1) + " (" + kColumnNames[f.bad_column] +
           ") is not finite ('" + std::string(f.bad_text) + "')";
  Vec3 position(f.v[0], f.v[1], f.v[2]);
  if (up_axis == UpAxis::y) position = Vec3(position.x(), -position.z(), position.y());
  out.position = position;  // a waypoint skipped for its normal still has a place to mark
  Vec3 normal(f.v[3], f.v[4], f.v[5]);
  const double length = normal.norm();
  if (!(length > 1e-12) || !std::isfinite(length)) return std::string("zero-length normal");
  normal /= length;
  if (up_axis == UpAxis::y) normal = Vec3(normal.x(), -normal.z(), normal.y());
  out = {position, normal, line};
  return std::nullopt;
}

ParsedLayer parse_layer(const LayerFile& file, UpAxis up_axis) {
  ParsedLayer out;
  const std::string text = read_whole_file(file.path);
  const std::string file_name = file.path.string();
  out.waypoints.reserve(text.size() / 48 + 1);

  const char* p = text.data();
  const char* const end = p + text.size();
  std::uint32_t line = 0;
  while (p < end) {
    ++line;
    const char* line_end = static_cast<const char*>(std::memchr(p, '\n', static_cast<std::size_t>(end - p)));
    if (!line_end) line_end = end;
    const auto where = [&] { return file_name + ":" + std::to_string(line); };
    const LineFields f = parse_fields(p, line_end, file_name, line);
    p = line_end + 1;
    if (f.columns == 0) continue;  // blank line
    if (f.columns < 6)
      throw InputError(where(), "has " + std::to_string(f.columns) + " column" + (f.columns == 1 ? "" : "s") +
                                    ", expected 6 (x y z nx ny nz); column " + std::to_string(f.columns + 1) + " (" +
                                    kColumnNames[f.columns] + ") is missing; complete or remove the line");
    ++out.lines_read;
    RawWaypoint w;
    w.position = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
    if (auto reason = to_waypoint(f, up_axis, line, w)) {
      std::optional<Vec3> at;
      if (w.position.allFinite()) at = w.position;
      out.skipped.push_back({file_name, line, 0, std::move(*reason), at});
    } else {
      out.waypoints.push_back(w);
    }
  }
  if (out.waypoints.empty()) {
    if (out.lines_read == 0)
      throw InputError(file_name, "layer file has no waypoints; remove it or write one 'x y z nx ny nz' line each");
    throw InputError(file_name, "all " + std::to_string(out.lines_read) +
                                    " waypoints were skipped (first: line " + std::to_string(out.skipped[0].line) +
                                    ", " + out.skipped[0].reason + "); fix the layer file");
  }
  return out;
}

//! The folder's layer files in print order; InputError when there are none or it cannot be listed.
std::vector<LayerFile> list_layer_files(const std::filesystem::path& folder, std::vector<std::string>& not_read) {
  const std::string where = folder.string();
  std::error_code ec;
  if (!std::filesystem::exists(folder, ec))
    throw InputError(where, "waypoint folder not found; pass the folder that holds the layer files N.txt / NS.txt");
  if (!std::filesystem::is_directory(folder, ec))
    throw InputError(where, "not a folder; pass the folder that holds the layer files N.txt / NS.txt, not a file");
  std::vector<LayerFile> files;
  for (std::filesystem::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    if (!it->is_regular_file(ec)) continue;
    if (auto file = layer_file(it->path())) files.push_back(std::move(*file));
    else if (it->path().extension() == ".txt") not_read.push_back(it->path().filename().string());
  }
  std::sort(not_read.begin(), not_read.end());
  if (ec) throw InputError(where, "cannot list the waypoint folder (" + ec.message() + "); check its permissions");
  if (files.empty())
    throw InputError(where, "no layer files in the folder; expected files named N.txt (N a number, print order) "
                            "or NS.txt for support layers");
  std::sort(files.begin(), files.end(), print_order);
  return files;
}

//! Files parsed in parallel into per-file slots; the first failing file in print order throws,
//! whatever the thread count.
std::vector<ParsedLayer> parse_layers(const std::vector<LayerFile>& files, const WaypointReaderOptions& options) {
  std::vector<ParsedLayer> parsed(files.size());
  unsigned threads = options.threads != 0 ? options.threads : std::max(1u, std::thread::hardware_concurrency());
  threads = static_cast<unsigned>(std::min<std::size_t>(threads, files.size()));
  std::atomic<std::size_t> next{0};
  const auto work = [&] {
    for (std::size_t i; (i = next.fetch_add(1)) < files.size();) {
      try {
        parsed[i] = parse_layer(files[i], options.up_axis);
      } catch (...) {
        parsed[i].error = std::current_exception();
      }
    }
  };
  if (threads <= 1) {
    work();
  } else {
    std::vector<std::jthread> pool;
    for (unsigned t = 0; t < threads; ++t) pool.emplace_back(work);
  }
  for (const auto& layer : parsed)
    if (layer.error) std::rethrow_exception(layer.error);
  return parsed;
}

//! One layer's waypoints cut into toolpaths at jumps, duplicates merged, turned up when most of
//! its normals point down; ids run on from `next_id`.
Layer build_layer(const LayerFile& file, ParsedLayer& source, const WaypointReaderOptions& options, PrintJob& job,
                  std::size_t& next_id) {
  Layer layer;
  layer.name = file.name;
  layer.source = file.path;
  layer.support = file.support;
  job.waypoints_read += source.lines_read;
  for (auto& skipped : source.skipped) job.skipped.push_back(std::move(skipped));

  const std::size_t down = static_cast<std::size_t>(std::count_if(
      source.waypoints.begin(), source.waypoints.end(), [](const RawWaypoint& w) { return w.normal.z() < 0.0; }));
  // Division, not multiplication, so that exactly 20% compares equal to the 0.2 threshold.
  const bool flip = static_cast<double>(down) / static_cast<double>(source.waypoints.size()) > options.flip_share;
  if (flip) ++job.layers_flipped;

  const double jump = layer.support ? options.support_jump_mm : options.jump_mm;
  const RawWaypoint* previous = nullptr;
  for (const RawWaypoint& raw : source.waypoints) {
    if (previous) {
      const double step = (raw.position - previous->position).norm();
      if (step <= options.duplicate_tolerance_mm) {
        ++job.duplicates_merged;
        continue;
      }
      if (step > jump) layer.toolpaths.emplace_back();
    } else {
      layer.toolpaths.emplace_back();
    }
    Waypoint w;
    w.position_mm = raw.position;
    w.orientation = flip ? Vec3(-raw.normal) : raw.normal;
    w.width_mm = options.default_width_mm;
    w.id = next_id++;
    w.source_line = raw.line;
    layer.toolpaths.back().waypoints.push_back(w);
    previous = &raw;
  }
  source.waypoints = {};
  return layer;
}

}  // namespace

PrintJob read_waypoint_folder(const std::filesystem::path& folder, const WaypointReaderOptions& options) {
  std::vector<std::string> not_read;
  const std::vector<LayerFile> files = list_layer_files(folder, not_read);
  std::vector<ParsedLayer> parsed = parse_layers(files, options);
  PrintJob job;
  job.files_not_read = std::move(not_read);
  job.layers.reserve(files.size());
  std::size_t next_id = 0;
  for (std::size_t i = 0; i < files.size(); ++i) job.layers.push_back(build_layer(files[i], parsed[i], options, job, next_id));
  return job;
}

}  // namespace maam
