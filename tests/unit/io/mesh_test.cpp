#include <gtest/gtest.h>

#include <clocale>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "maam/error.hpp"
#include "maam/io/mesh.hpp"

namespace {

namespace fs = std::filesystem;

class MeshTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("maam_mesh_" + std::string(info->name()) + "_" + std::to_string(std::random_device{}()));
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  fs::path write(const std::string& name, const std::string& text) const {
    const fs::path file = dir_ / name;
    std::ofstream(file, std::ios::binary) << text;
    return file;
  }
  static std::string read(const fs::path& file) {
    std::ifstream in(file, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }
  fs::path dir_;
};

TEST_F(MeshTest, SaveThenLoadGivesTheSameMesh) {
  maam::TriangleMesh mesh;
  mesh.vertices = {{0.f, 0.f, 0.f}, {1.5f, -2.f, 0.25f}, {3.f, 4.f, -5.125f}, {-1.f, 7.f, 2.f}};
  mesh.triangles = {{0, 1, 2}, {0, 2, 3}};
  const fs::path file = dir_ / "mesh.obj";
  maam::save_obj(mesh, file);
  const maam::TriangleMesh back = maam::load_obj(file);
  ASSERT_EQ(back.vertices.size(), mesh.vertices.size());
  ASSERT_EQ(back.triangles.size(), mesh.triangles.size());
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
    EXPECT_LT((back.vertices[i] - mesh.vertices[i]).norm(), 1e-6f) << "vertex " << i;
  EXPECT_EQ(back.triangles, mesh.triangles);
}

TEST_F(MeshTest, SaveWritesPointDecimalsWhateverTheLocale) {
  // A comma-decimal C locale must not leak into the file (to_chars ignores it).
  const char* previous = std::setlocale(LC_NUMERIC, nullptr);
  const std::string saved = previous ? previous : "C";
  const bool german = std::setlocale(LC_NUMERIC, "de_DE.UTF-8") != nullptr;
  maam::TriangleMesh mesh;
  mesh.vertices = {{1.5f, -2.f, 0.25f}, {0.f, 1.f, 0.f}, {1.f, 0.f, 0.f}};
  mesh.triangles = {{0, 1, 2}};
  const fs::path file = dir_ / "locale.obj";
  maam::save_obj(mesh, file);
  std::setlocale(LC_NUMERIC, saved.c_str());
  EXPECT_EQ(read(file), "v 1.500000 -2.000000 0.250000\nv 0.000000 1.000000 0.000000\n"
                        "v 1.000000 0.000000 0.000000\nf 1 2 3\n")
      << (german ? "with de_DE numeric locale" : "de_DE locale not installed; checked in C locale");
}

TEST_F(MeshTest, PolygonsAreFanTriangulated) {
  const fs::path file = write("poly.obj",
                              "# quad and pentagon\n"
                              "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nv 3 1 0\nv 2 2 0\n"
                              "vt 0 0\nvn 0 0 1\n"
                              "f 1/1/1 2/1/1 3/1/1 4/1/1\n"
                              "f 2 5 6 7 3\n");
  const maam::TriangleMesh mesh = maam::load_obj(file);
  ASSERT_EQ(mesh.vertices.size(), 7u);
  const std::vector<std::array<std::uint32_t, 3>> expected = {{0, 1, 2}, {0, 2, 3}, {1, 4, 5}, {1, 5, 6}, {1, 6, 2}};
  EXPECT_EQ(mesh.triangles, expected);
}

TEST_F(MeshTest, NegativeIndicesCountFromTheEnd) {
  const fs::path file = write("relative.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n");
  const maam::TriangleMesh mesh = maam::load_obj(file);
  ASSERT_EQ(mesh.triangles.size(), 1u);
  EXPECT_EQ(mesh.triangles[0], (std::array<std::uint32_t, 3>{0, 1, 2}));
}

TEST_F(MeshTest, MissingFileNamesTheFile) {
  try {
    maam::load_obj(dir_ / "absent_surface.obj");
    FAIL() << "expected InputError";
  } catch (const maam::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("absent_surface.obj"), std::string::npos) << e.what();
    EXPECT_NE(e.where().find("absent_surface.obj"), std::string::npos);
  }
}

TEST_F(MeshTest, FaceBeyondTheVerticesNamesTheFile) {
  const fs::path file = write("broken_faces.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
  try {
    maam::load_obj(file);
    FAIL() << "expected InputError";
  } catch (const maam::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("broken_faces.obj"), std::string::npos) << e.what();
  }
}

TEST(MeshReference, ExtruderHeadHasItsVertices) {
  const fs::path file = MAAM_SHARED_DIR "/datasets/maam-reference/models/CNCmodel/extruderHead.obj";
  if (!fs::exists(file)) GTEST_SKIP() << "reference data not found at " << file << " (needs ../shared beside the checkout)";
  const maam::TriangleMesh mesh = maam::load_obj(file);
  EXPECT_EQ(mesh.vertices.size(), 281u);
  EXPECT_EQ(mesh.triangles.size(), 558u);
  float top = -1e9f, bottom = 1e9f;
  for (const auto& v : mesh.vertices) {
    top = std::max(top, v.z());
    bottom = std::min(bottom, v.z());
  }
  EXPECT_NEAR(bottom, 0.f, 1e-3f);  // the tip
  EXPECT_NEAR(top, 30.f, 1e-3f);    // top of the cylinder
}

}  // namespace
