#include <iostream>

#include "opo/apps/cli.h"
#include "opo/core/io.h"

int main(int argc, char** argv) {
  opo::configure_process_allocator();
  std::vector<std::string> args(argv + 1, argv + argc);
  return opo::apps::run_cli(args, std::cout, std::cerr);
}
