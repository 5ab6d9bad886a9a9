#include <iostream>

#include "opo/apps/cli.h"

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  return opo::apps::run_cli(args, std::cout, std::cerr);
}
