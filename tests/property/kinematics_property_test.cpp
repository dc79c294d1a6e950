// Seeded random checks of the kinematic chain for the paper's configurations, B/C and A/C:
// FK(IK(x)) = x, both IK solutions give the orientation, the part is rotated and never mirrored,
// and the reference machine matches the dataset README's closed form.
// MAAM_PROPERTY_CASES sets the number of cases per chain (default 2000), MAAM_PROPERTY_SEED the seed.
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstdint>
#include <functional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "maam/machine/kinematics.hpp"
#include "maam/machine/machine_profile.hpp"

namespace maam {
namespace {

std::uint64_t env_or(const char* name, std::uint64_t fallback) {
  const char* text = std::getenv(name);
  if (text == nullptr || *text == '\0') return fallback;
  return std::strtoull(text, nullptr, 10);
}

std::uint64_t case_count() { return env_or("MAAM_PROPERTY_CASES", 2000); }
std::uint64_t base_seed() { return env_or("MAAM_PROPERTY_SEED", 20210601); }

RotaryAxis axis(char letter, AxisSide side, Vec3 direction, Vec3 pivot_mm, bool continuous) {
  RotaryAxis a;
  a.letter = letter;
  a.side = side;
  a.direction = direction;
  a.pivot_mm = pivot_mm;
  a.continuous = continuous;
  return a;
}

// The shipped reference profile: the chain under test is the one vendors get.
KinematicChain reference_bc() {
  return load_machine_profile(std::string(MAAM_SOURCE_DIR) + "/machine_profiles/reference_platform_bc.json").chain();
}

struct ChainCase {
  std::string label;
  std::function<KinematicChain()> make;
  std::vector<Vec3> tool_offsets_mm;
  std::uint64_t seed_offset;              //!< each chain draws its own sequence
};

const ChainCase kChains[] = {
    {"III_BC_reference", reference_bc, {Vec3::Zero(), Vec3(40, 0, 0)}, 1},
    {"III_AC",
     [] {
       return KinematicChain({axis('A', AxisSide::table, Vec3::UnitX(), Vec3::Zero(), false),
                              axis('C', AxisSide::table, Vec3::UnitZ(), Vec3::Zero(), true)},
                             Vec3(0, 0, 40.5));
     },
     {Vec3::Zero(), Vec3(0, 35, 2)}, 2},
    {"I_BC_table_C_head_B",
     [] {
       // Tip 30 mm below the B pivot; the C table's axis is offset from the machine origin.
       return KinematicChain({axis('C', AxisSide::table, Vec3::UnitZ(), Vec3(5, -3, 0), true),
                              axis('B', AxisSide::head, Vec3::UnitY(), Vec3(0, 0, 30), false)},
                             Vec3(0, 0, 20));
     },
     {Vec3::Zero(), Vec3(12, -4, 1)}, 3},
    {"II_BC_head_C_then_B",
     [] {
       // Tool 50 mm below where the C and B axes meet.
       return KinematicChain({axis('C', AxisSide::head, Vec3::UnitZ(), Vec3(0, 0, 50), true),
                              axis('B', AxisSide::head, Vec3::UnitY(), Vec3(0, 0, 50), false)},
                             Vec3(0, 0, 10));
     },
     {Vec3::Zero(), Vec3(-8, 6, 0)}, 4},
    {"I_AC_table_C_head_A",
     [] {
       // Tip 45 mm below the A pivot, which sits off the carriage origin; the C table is offset too.
       return KinematicChain({axis('C', AxisSide::table, Vec3::UnitZ(), Vec3(-4, 7, 0), true),
                              axis('A', AxisSide::head, Vec3::UnitX(), Vec3(2, 0, 45), false)},
                             Vec3(0, 0, 15));
     },
     {Vec3::Zero(), Vec3(0, 20, -3)}, 5},
    {"II_AC_head_C_then_A",
     [] {
       // The A pivot is below the C pivot and off the C axis, so r != 0 (tip off the C axis).
       return KinematicChain({axis('C', AxisSide::head, Vec3::UnitZ(), Vec3(0, 0, 60), false),
                              axis('A', AxisSide::head, Vec3::UnitX(), Vec3(0, 6, 40), false)},
                             Vec3(0, 0, 5));
     },
     {Vec3::Zero(), Vec3(10, 0, 0)}, 6},
};

// Every shipped machine: the chains vendors copy from are the ones tested.
std::vector<ChainCase> shipped_chains() {
  std::vector<ChainCase> out;
  std::uint64_t seed = 100;
  for (const char* name : {"linuxcnc_table_c_head_b", "head_cb_rs274", "trunnion_ac_linuxcnc", "rrf_table_c_head_a",
                           "marlin_head_ca_limited", "linuxcnc_tcp_trunnion_ac"}) {
    const std::string file = std::string(MAAM_SOURCE_DIR) + "/machine_profiles/" + name + ".json";
    std::vector<Vec3> offsets;
    for (const Tool& t : load_machine_profile(file).tools) offsets.push_back(t.offset_mm);
    offsets.push_back(Vec3(7, -5, 3));  // a second tool off the nozzle axis
    out.push_back({std::string("shipped_") + name, [file] { return load_machine_profile(file).chain(); }, offsets, seed++});
  }
  return out;
}

class KinematicsProperty : public ::testing::TestWithParam<ChainCase> {};

std::string describe(std::uint64_t seed, std::uint64_t i, const Vec3& p, const Vec3& n) {
  std::ostringstream out;
  out.precision(17);
  out << "seed " << seed << " case " << i << " p = (" << p.transpose() << ") n = (" << n.transpose() << ")";
  return out.str();
}

TEST_P(KinematicsProperty, ForwardOfInverseReproducesThePose) {
  const ChainCase& c = GetParam();
  const KinematicChain chain = c.make();
  const std::uint64_t seed = base_seed() + c.seed_offset;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> coord(-120.0, 120.0);
  std::uniform_real_distribution<double> hint(-kPi, kPi);

  int failures = 0;
  auto check = [&](bool ok, const std::string& what, const std::string& where) {
    if (ok) return;
    if (++failures <= 5) ADD_FAILURE() << c.label << ": " << what << " at " << where;
  };

  const std::uint64_t cases = case_count();
  std::uint64_t two_solution_cases = 0;
  for (std::uint64_t i = 0; i < cases; ++i) {
    Vec3 n(gauss(rng), gauss(rng), gauss(rng));
    n.normalize();
    // Every tenth case sits exactly on the singular direction (either pole), where the hint decides.
    if (i % 10 == 9) n = (i % 20 == 19 ? -1.0 : 1.0) * chain.singular_direction();
    const Vec3 p(coord(rng), coord(rng), coord(rng));
    const double singular_hint = hint(rng);
    const std::string where = describe(seed, i, p, n);

    const OrientationSolutions s = chain.inverse_orientation(n, singular_hint);
    check(s.count >= 1, "no IK solution for a reachable orientation", where);
    if (s.count == 2) ++two_solution_cases;
    for (int k = 0; k < s.count; ++k) {
      const auto& rotary = s.rotary_rad[k];
      check(rotary[0] > -kPi - 1e-15 && rotary[0] <= kPi + 1e-15 && rotary[1] > -kPi - 1e-15 &&
                rotary[1] <= kPi + 1e-15,
            "IK angle outside (-pi, pi]", where);
      check((chain.orientation(rotary) - n).norm() < 1e-12, "orientation(IK solution " + std::to_string(k) + ") != n",
            where);

      for (const Vec3& offset : c.tool_offsets_mm) {
        AxisConfig q;
        q.rotary_rad = rotary;
        q.linear_mm = chain.linear_for(p, rotary, offset);
        const ToolPose pose = chain.forward(q, offset);
        check((pose.tip_mm - p).norm() < 1e-9, "FK tip differs from p by " + std::to_string((pose.tip_mm - p).norm()),
              where);
        check((pose.axis - n).norm() < 1e-12, "FK axis differs from n", where);

        // Rigid motions only: orthonormal rotation with det +1 (the part is never mirrored).
        for (const Eigen::Isometry3d& t : {chain.part_to_machine(rotary), chain.head_to_machine(q)}) {
          const Eigen::Matrix3d r = t.linear();
          check(std::abs(r.determinant() - 1.0) < 1e-12, "transform determinant is not +1", where);
          check((r.transpose() * r - Eigen::Matrix3d::Identity()).norm() < 1e-12, "rotation is not orthonormal",
                where);
        }
      }
    }
    if (s.count == 2) {
      // The two solutions are distinct configurations reaching the same orientation.
      const double d = std::abs(wrap_angle(s.rotary_rad[0][0] - s.rotary_rad[1][0])) +
                       std::abs(wrap_angle(s.rotary_rad[0][1] - s.rotary_rad[1][1]));
      check(d > 1e-12, "two identical solutions reported", where);
    }
    if (chain.singular_angle(n) == 0.0 && s.count >= 1) {
      check(std::abs(wrap_angle(s.rotary_rad[0][chain.singular_axis()] - singular_hint)) < 1e-12,
            "the singular axis did not take the hint", where);
    }
  }
  EXPECT_EQ(failures, 0) << c.label << ": " << failures << " failed checks in " << cases << " cases (seed " << seed
                         << ")";
  // Away from the singular direction the IK has two solutions; most random cases are there.
  EXPECT_GE(two_solution_cases, cases * 8 / 10);
}

INSTANTIATE_TEST_SUITE_P(Configurations, KinematicsProperty, ::testing::ValuesIn(kChains),
                         [](const auto& test) { return test.param.label; });
INSTANTIATE_TEST_SUITE_P(ShippedMachines, KinematicsProperty, ::testing::ValuesIn(shipped_chains()),
                         [](const auto& test) { return test.param.label; });

// The dataset README's closed form for the machine the reference data was printed on:
// B = -acos(nz), C = -atan2(ny, nx), second solution (-B, C + 180 deg), and
// machine XYZ = Ry(B) Rz(C) (p + (0, 0, 40.5)).
TEST(KinematicsReference, MatchesTheDatasetClosedForm) {
  const KinematicChain chain = reference_bc();
  const std::uint64_t seed = base_seed();
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> coord(-120.0, 120.0);

  int failures = 0;
  auto check = [&](bool ok, const std::string& what, const std::string& where) {
    if (ok) return;
    if (++failures <= 5) ADD_FAILURE() << what << " at " << where;
  };
  auto matches = [](const std::array<double, 2>& a, double b, double c, double tol) {
    return std::abs(wrap_angle(a[0] - b)) < tol && std::abs(wrap_angle(a[1] - c)) < tol;
  };

  const std::uint64_t cases = case_count();
  for (std::uint64_t i = 0; i < cases; ++i) {
    Vec3 n(gauss(rng), gauss(rng), gauss(rng));
    n.normalize();
    const Vec3 p(coord(rng), coord(rng), coord(rng));
    const std::string where = describe(seed, i, p, n);
    // C is ill-conditioned next to the pole; the closed form and the chain agree to ~1e-16/sin(B).
    const double sin_b = std::hypot(n.x(), n.y());
    if (sin_b < 1e-6) continue;
    const double tol = 1e-12 / sin_b;

    const double b = -std::acos(n.z());
    const double c = -std::atan2(n.y(), n.x());
    const OrientationSolutions s = chain.inverse_orientation(n);
    check(s.count == 2, "expected two solutions", where);
    bool first = false, second = false;
    for (int k = 0; k < s.count; ++k) {
      first |= matches(s.rotary_rad[k], b, c, tol);
      second |= matches(s.rotary_rad[k], -b, c + kPi, tol);
    }
    check(first, "no solution equals (B, C) = (-acos nz, -atan2(ny, nx))", where);
    check(second, "no solution equals (-B, C + 180 deg)", where);

    // README check: n = (-cos C sin B, sin B sin C, cos B) in the workpiece frame.
    const Vec3 n_closed(-std::cos(c) * std::sin(b), std::sin(b) * std::sin(c), std::cos(b));
    check((n_closed - n).norm() < 1e-12, "README orientation formula disagrees", where);

    const Vec3 expected =
        Eigen::AngleAxisd(b, Vec3::UnitY()) * (Eigen::AngleAxisd(c, Vec3::UnitZ()) * (p + Vec3(0, 0, 40.5)));
    const Vec3 xyz = chain.linear_for(p, {b, c}, Vec3::Zero());
    check((xyz - expected).norm() < 1e-9, "machine XYZ differs from Ry(B) Rz(C) (p + (0, 0, 40.5))", where);
  }
  EXPECT_EQ(failures, 0) << failures << " failed checks in " << cases << " cases (seed " << seed << ")";
}

}  // namespace
}  // namespace maam
