// Reads a g2o file with an installed asapp and prints its size (checked by install_test.cmake).
#include <iostream>

#include "asapp/common/errors.h"
#include "asapp/config.h"
#include "asapp/graph/g2o_io.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: asapp_consumer GRAPH.g2o\n";
    return 2;
  }
  try {
    const asapp::PoseGraph graph = asapp::ReadG2o(argv[1]);
    std::cout << "asapp " << ASAPP_VERSION_STRING << ": " << graph.num_poses() << " poses, "
              << graph.num_measurements() << " edges\n";
  } catch (const asapp::InvalidInput& e) {
    std::cerr << e.what() << '\n';
    return 2;
  }
  return 0;
}
