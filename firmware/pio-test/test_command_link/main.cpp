// `pio test -e native`: the GoogleTest suite firmware/tests/test_command_link.cpp (also run by ctest).
#include <gtest/gtest.h>

#include "../../tests/test_command_link.cpp"

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
