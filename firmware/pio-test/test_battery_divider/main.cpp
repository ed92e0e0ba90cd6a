// `pio test -e native`: the GoogleTest suite firmware/tests/test_battery_divider.cpp (also run by ctest).
#include <gtest/gtest.h>

#include "../../tests/test_battery_divider.cpp"

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
