// The Monte Carlo study of docs/identification.md ("Intervals that mean what they say"):
//   build/identify/identify_study mechanics [SEEDS] [DURATION_S]
//   build/identify/identify_study joint [SEEDS] [DURATION_S] [STOP_FRACTION]
// prints the coverage table in Markdown.
#include <cstdio>
#include <cstdlib>
#include <string>

#include "pneuforce/core/error.hpp"
#include "pneuforce/identify/study.hpp"

int main(int argc, char** argv) {
  namespace id = pneuforce::identify;
  if (argc < 2 || (std::string(argv[1]) != "mechanics" && std::string(argv[1]) != "joint")) {
    std::fprintf(stderr, "usage: identify_study mechanics|joint [SEEDS] [DURATION_S] [STOP_FRACTION]\n");
    return 1;
  }
  id::StudyOptions o;
  o.study = std::string(argv[1]) == "joint" ? id::StudyCase::joint : id::StudyCase::mechanics;
  if (argc > 2) o.seeds = std::atoi(argv[2]);
  if (argc > 3) o.duration_s = std::atof(argv[3]);
  if (argc > 4) o.stop_fraction_of_std_error = std::atof(argv[4]);
  std::string command = "build/identify/identify_study";
  for (int i = 1; i < argc; ++i) command += std::string(" ") + argv[i];
  try {
    const id::StudyResult r = id::run_study(o);
    std::printf("%s", r.markdown(command).c_str());
    return r.failed == 0 ? 0 : 2;
  } catch (const pneuforce::InputError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
}
