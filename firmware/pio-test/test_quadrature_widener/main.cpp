// `pio test -e native`: the GoogleTest suite firmware/tests/test_quadrature_widener.cpp (also run by ctest).
#include <gtest/gtest.h>

#include "../../tests/test_quadrature_widener.cpp"

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
