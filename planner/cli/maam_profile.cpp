// maam-profile: checks machine profiles, shows their resolved and derived values, and draws the
// machine in a pose so a vendor can see whether the offsets are right.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "maam/collision/carriage.hpp"
#include "maam/error.hpp"
#include "maam/machine/machine_profile.hpp"
#include "maam/machine/profile_tools.hpp"

namespace {

namespace fs = std::filesystem;

void write_text(const fs::path& file, const std::string& text) {
  std::ofstream out(file, std::ios::binary);
  if (!out) throw maam::InputError(file.string(), "cannot open for writing; check the folder exists and is writable");
  out << text;
  if (!out) throw maam::InputError(file.string(), "writing failed (disk full?)");
}

//! Single quotes around a path for /bin/sh; a quote inside becomes '\''.
std::string shell_quoted(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

void render(const fs::path& profile_file, const fs::path& output, const std::string& pose) {
  const maam::MachineProfile m = maam::load_machine_profile(maam::resolve_machine_profile(profile_file.string()));
  const std::string svg = maam::render_profile_svg(m, maam::parse_pose(m, pose));
  const std::string ext = output.extension().string();
  if (ext == ".svg") {
    write_text(output, svg);
    return;
  }
  if (ext != ".png") throw maam::InputError("--output", "\"" + output.string() + "\": name an .svg or .png file");
  // PNG: the SVG rasterised by librsvg's converter (installer/setup.sh installs it).
  fs::path svg_file = output;
  svg_file.replace_extension(".svg");
  write_text(svg_file, svg);
  const std::string command = "rsvg-convert --format=png --output " + shell_quoted(output.string()) + " " +
                              shell_quoted(svg_file.string()) + " 2>&1";
  if (std::system(command.c_str()) != 0)
    throw maam::InputError("--output", "converting " + svg_file.string() +
                                           " to PNG failed; install librsvg2-bin (rsvg-convert) or ask for an .svg");
  std::error_code ec;
  fs::remove(svg_file, ec);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Checks, shows and draws maam machine profiles."};
  app.require_subcommand(1);

  std::vector<fs::path> files;
  auto* validate = app.add_subcommand("validate", "check profiles; exit status 0 only when every one is valid");
  validate->add_option("files", files, "profile JSON files or names from machine_profiles/")->required();

  fs::path show_file;
  auto* show = app.add_subcommand("show", "resolved values and derived quantities");
  show->add_option("file", show_file, "profile JSON file or name")->required();

  fs::path render_file, output;
  std::string pose;
  auto* draw = app.add_subcommand("render", "a picture of head, platform and axes in a pose");
  draw->add_option("file", render_file, "profile JSON file or name")->required();
  draw->add_option("--output", output, "picture to write: .svg, or .png (needs rsvg-convert)")->required();
  draw->add_option("--pose", pose, "axis values by letter, mm and deg, e.g. X=0,Z=50,B=30,C=45 (others 0)");
  CLI11_PARSE(app, argc, argv);

  if (*validate) {
    int invalid = 0;
    for (const fs::path& f : files) {
      try {
        const maam::MachineProfile m = maam::load_machine_profile(maam::resolve_machine_profile(f.string()));
        maam::carriage_parts(m, maam::load_obj(m.head_mesh));  // every tool's nozzle in the carriage
        std::printf("%s: valid (%s, %s, dialect %s)\n", m.source.string().c_str(), m.name.c_str(),
                    m.configuration.c_str(), maam::to_string(m.dialect));
      } catch (const maam::InputError& e) {
        ++invalid;
        std::fprintf(stderr, "%s\n", e.what());
      }
    }
    if (invalid > 0) std::fprintf(stderr, "maam-profile: %d of %zu profiles invalid\n", invalid, files.size());
    return invalid == 0 ? 0 : 1;
  }
  try {
    if (*show) {
      const maam::MachineProfile m = maam::load_machine_profile(maam::resolve_machine_profile(show_file.string()));
      std::fputs(maam::describe_profile(m).c_str(), stdout);
    } else {
      render(render_file, output, pose);
      std::printf("maam-profile: wrote %s\n", output.string().c_str());
    }
  } catch (const maam::InputError& e) {
    std::fprintf(stderr, "maam-profile: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
