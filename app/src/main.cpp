// drillsim executable: everything lives in the library (app/src/cli.cpp).
#include "drillsim/app/cli.hpp"

int main(int argc, char** argv) { return drillsim::app::cli_main(argc, argv); }
