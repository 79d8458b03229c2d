#include <CLI/CLI.hpp>
#include <iostream>

int main(int argc, char** argv) {
  CLI::App app{"sedpack: sedimentation of ellipsoidal grains into loose packings"};
  app.require_subcommand(1);
  CLI11_PARSE(app, argc, argv);
  return 0;
}
