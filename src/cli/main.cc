#include <iostream>

#include "df3d/cli/cli.h"

int main(int argc, char** argv) { return df3d::cli::Main(argc, argv, std::cout, std::cerr); }
