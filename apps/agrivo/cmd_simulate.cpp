// agrivo simulate SCENARIO -o DIR [--seed N] [--threads N] [--frames N] [--print-config]
// agrivo simulate --list
// Renders a named or YAML scenario into an ASL / EuRoC folder with its ground truth
// (docs/simulator.md).

#include <fmt/format.h>

#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include "agrivo/core/error.h"
#include "agrivo/io/asl_writer.h"
#include "agrivo/io/scenario_io.h"
#include "agrivo/sim/scenario.h"
#include "agrivo/sim/sequence_sim.h"
#include "commands.h"

namespace agrivo::cli {
namespace {

struct SimulateArgs {
  std::string scenario;               // catalogue name or .yaml file
  std::string out_dir;                // output ASL folder
  std::optional<std::uint64_t> seed;  // overrides the scenario's seed
  int threads = 0;                    // 0: all hardware threads
  int frames = 0;                     // 0: the scenario's own count
  bool print_config = false;          // print the resolved scenario YAML
  bool list = false;                  // list the named scenarios
};

void list() {
  std::size_t width = 0;
  const auto names = sim::scenarioNames();
  for (const auto& n : names) width = std::max(width, n.name.size());
  for (const auto& n : names) fmt::print("{:<{}}  {}\n", n.name, width, n.description);
  fmt::print(
      "\nAlso: mono-straight-<tape|concrete|sand|gravel>-<metres>m for any distance, "
      "mono-spin-<deg>, or a scenario .yaml file (docs/simulator.md).\n");
}

void run(const SimulateArgs& a, Context& ctx) {
  if (a.list) {
    list();
    ctx.exit_code = 0;
    return;
  }
  sim::Scenario s = loadScenario(a.scenario);
  if (a.seed) s.seed = *a.seed;
  if (a.frames > 0) s.max_frames = a.frames;
  if (a.print_config) {
    std::cout << scenarioToYaml(s);
    if (a.out_dir.empty()) {
      ctx.exit_code = 0;
      return;
    }
  }
  const int threads = a.threads > 0
                          ? a.threads
                          : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  const cv::Mat photo = loadScenarioPhoto(s);
  const sim::SequenceSimulator simulator(s, photo);
  const sim::RunSummary r = writeSimulatedSequence(a.out_dir, simulator, threads);
  const double duration_s = simulator.frameCount() > 1
                                ? nsToSeconds(simulator.frameTime(simulator.frameCount() - 1))
                                : 0.0;
  std::cerr << fmt::format(
      "agrivo simulate: {} ({} camera{}): {} frames written, {} dropped, {:.2f} s of sequence\n"
      "  rendered in {:.2f} s on {} thread{} ({:.2f} frames/s)\n  output: {}\n",
      s.name, simulator.cameraCount(), simulator.cameraCount() == 1 ? "" : "s", r.frames_rendered,
      r.frames_dropped, duration_s, r.render_seconds, r.threads, r.threads == 1 ? "" : "s",
      r.framesPerSecond(), a.out_dir);
  ctx.exit_code = 0;
}

}  // namespace

void addSimulateCommand(CLI::App& app, Context& ctx) {
  auto args = std::make_shared<SimulateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "simulate",
      "Render a simulated sequence (named scenario or YAML file) into an ASL/EuRoC folder with "
      "ground truth (docs/simulator.md).");
  cmd->add_option("SCENARIO", args->scenario, "scenario name (see --list) or scenario .yaml file");
  cmd->add_option("-o,--output", args->out_dir, "output folder (ASL layout)");
  cmd->add_option("--seed", args->seed, "seed of the textures, noise, drops and perturbations");
  cmd->add_option("--threads", args->threads, "rendering threads (0: all cores)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--frames", args->frames, "render only the first N frames (0: all)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_flag("--print-config", args->print_config,
                "print the resolved scenario as YAML (without -o: print only)");
  cmd->add_flag("--list", args->list, "list the named scenarios");
  cmd->callback([args, &ctx]() {
    if (!args->list) {
      if (args->scenario.empty()) throw CLI::RequiredError("SCENARIO");
      if (args->out_dir.empty() && !args->print_config) throw CLI::RequiredError("-o,--output");
    }
    run(*args, ctx);
  });
}

}  // namespace agrivo::cli
