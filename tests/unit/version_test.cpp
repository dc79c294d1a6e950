#include <gtest/gtest.h>

#include <string>

#include "maam/version.hpp"

TEST(Version, MatchesProjectVersion) { EXPECT_EQ(std::string(maam::version()), "0.1.0"); }
