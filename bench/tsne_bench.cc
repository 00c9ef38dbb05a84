// t-SNE alone on the affinities df3d_embed_bench saved (OUT/p_*.npy): time and exact KL(P||Q)
// for the given optimiser and interpolation options, so they can be tuned side by side.
//   df3d_tsne_bench OUT_DIR [--iterations N] [--exaggeration-iterations N] [--learning-rate L]
//                   [--near-boxes B] [--min-boxes M] [--nodes K] [--box-width W] [--threads T]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <map>
#include <string>

#include "df3d/embed/tsne.h"
#include "df3d/io/npy.h"

namespace {

using namespace df3d;
namespace fs = std::filesystem;

SparseAffinities LoadAffinities(const fs::path& dir) {
  const NpyArray indptr = ReadNpy(dir / "p_indptr.npy");
  const NpyArray indices = ReadNpy(dir / "p_indices.npy");
  const NpyArray values = ReadNpy(dir / "p_values.npy");
  SparseAffinities p;
  p.n = static_cast<int>(indptr.size()) - 1;
  p.row_start.assign(indptr.data<std::int64_t>(), indptr.data<std::int64_t>() + indptr.size());
  p.col.assign(indices.data<std::int32_t>(), indices.data<std::int32_t>() + indices.size());
  p.value.assign(values.data<double>(), values.data<double>() + values.size());
  return p;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || argc % 2 != 0) {
    std::fprintf(stderr, "usage: df3d_tsne_bench OUT_DIR [--option value]...\n");
    return 2;
  }
  TsneOptions options;
  options.threads = 2;
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    const double value = std::atof(argv[i + 1]);
    const std::map<std::string, std::function<void()>> setters = {
        {"--iterations", [&] { options.iterations = static_cast<int>(value); }},
        {"--exaggeration-iterations", [&] { options.exaggeration_iterations = static_cast<int>(value); }},
        {"--learning-rate", [&] { options.learning_rate = value; }},
        {"--near-boxes", [&] { options.near_boxes = value; }},
        {"--min-boxes", [&] { options.min_boxes = static_cast<int>(value); }},
        {"--nodes", [&] { options.nodes = static_cast<int>(value); }},
        {"--box-width", [&] { options.box_width = value; }},
        {"--threads", [&] { options.threads = static_cast<int>(value); }},
    };
    const auto setter = setters.find(flag);
    if (setter == setters.end()) {
      std::fprintf(stderr, "unknown option %s\n", flag.c_str());
      return 2;
    }
    setter->second();
  }
  const SparseAffinities p = LoadAffinities(argv[1]);
  TsneReport report;
  const auto start = std::chrono::steady_clock::now();
  const Embedding y = RunTsne(p, options, {}, &report);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("n %d iterations %d seconds %.3f kl_reported %.4f kl_exact %.4f\n", p.n, report.iterations,
              seconds, report.kl_divergence, ExactKlDivergence(p, y, options.threads));
  return 0;
}
