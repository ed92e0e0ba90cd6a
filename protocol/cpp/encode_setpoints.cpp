// encode_setpoints: read one decimal literal per line on stdin, print the wire frame (hex) of
// Setpoint{left = v, right = -v}, v being the literal read as a C++ float would be
// (strtof: the nearest float32). The C++ half of the test that both encoders round every
// setpoint by the same rule (tests/protocol/test_protocol_rounding.py).
#include <stdio.h>
#include <stdlib.h>

#include "mitotiani_protocol.h"

int main() {
  using namespace mitotiani::proto;
  char line[64];
  uint8_t wire[kMaxWireSize];
  while (fgets(line, sizeof line, stdin) != nullptr) {
    const float v = strtof(line, nullptr);
    const Setpoint m{v, -v};
    const size_t n = encode(m, 0, wire, sizeof wire);
    if (n == 0) {
      printf("refused\n");
      continue;
    }
    for (size_t i = 0; i < n; ++i) printf("%02x", wire[i]);
    printf("\n");
  }
  return 0;
}
