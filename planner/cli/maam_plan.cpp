// maam-plan: curved-layer waypoints in, 5-axis G-code and a plan report out.
#include <cstdio>

#include "maam/version.hpp"

int main() {
  std::printf("maam-plan %s\n", maam::version());
  return 0;
}
