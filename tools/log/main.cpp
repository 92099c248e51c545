// gatsbi-log FILE --csv DIR: flight log to CSV tables (see tools/log/README.md).
#include <cstdio>

#include "tools/log/log_csv.hpp"

int main(int argc, char** argv) { return gatsbi::tools::runGatsbiLog(argc, argv, stdout, stderr); }
