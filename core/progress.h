// Progress and cancellation for the long steps (segmentation, registration, set-up): the step
// reports how far it is, and the caller's answer can stop it.
#pragma once

#include <atomic>
#include <exception>
#include <functional>
#include <stdexcept>
#include <string>

namespace lanteri {

// Reports how far a long computation is (0..1) and what it is doing; returning false cancels
// it, and the computation then throws Cancelled.
using Progress = std::function<bool(double fraction, const std::string& stage)>;

class Cancelled : public std::runtime_error {
 public:
  Cancelled() : std::runtime_error("cancelled") {}
};

// One stage of a computation, mapped to [begin, end] of the caller's progress.
class ProgressStage {
 public:
  ProgressStage(const Progress& progress, double begin, double end, std::string stage)
      : progress_(progress), begin_(begin), end_(end), stage_(std::move(stage)) {}
  // Reports `within` (0..1) of this stage; throws Cancelled if the caller says stop.
  void report(double within) const;
  bool active() const { return bool(progress_); }
  static const ProgressStage& silent();  // reports nowhere, never stops

 private:
  const Progress& progress_;
  double begin_, end_;
  std::string stage_;
};

// Progress from inside an OpenMP loop. Only the thread that entered the loop calls back (a
// caller such as Python answers only on its own thread); once the caller says stop, every thread
// skips the iterations it has left, and finish() throws after the loop (exceptions must not
// leave an OpenMP region), re-throwing the callback's own error if it raised one.
class ParallelProgress {
 public:
  // Reports the stage's start (and may throw Cancelled): call it before the loop.
  ParallelProgress(const ProgressStage& stage, int iterations)
      : stage_(stage), iterations_(iterations) {
    stage_.report(0);
  }
  // Counts one iteration done; returns false once the work should stop.
  bool step();
  // Within a long iteration: asks again (calling thread) or looks (others); false: stop.
  bool poll();
  bool stopped() const { return stop_.load(std::memory_order_relaxed); }
  void finish() const;

 private:
  const ProgressStage& stage_;
  int iterations_;
  std::atomic<int> done_{0};
  std::atomic<bool> stop_{false};
  std::exception_ptr error_;
};

}  // namespace lanteri
