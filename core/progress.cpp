#include "progress.h"

#include <omp.h>

#include <algorithm>

namespace lanteri {

void ProgressStage::report(double within) const {
  if (progress_ && !progress_(begin_ + (end_ - begin_) * within, stage_)) throw Cancelled();
}

const ProgressStage& ProgressStage::silent() {
  static const Progress none;
  static const ProgressStage stage(none, 0.0, 1.0, "");
  return stage;
}

bool ParallelProgress::step() {
  done_.fetch_add(1, std::memory_order_relaxed);
  return poll();
}

bool ParallelProgress::poll() {
  if (stopped()) return false;
  if (stage_.active() && omp_get_thread_num() == 0) {
    try {
      const int done = done_.load(std::memory_order_relaxed);
      stage_.report(double(done) / double(std::max(iterations_, 1)));
    } catch (...) {
      error_ = std::current_exception();  // only this thread writes it
      stop_.store(true, std::memory_order_relaxed);
      return false;
    }
  }
  return true;
}

void ParallelProgress::finish() const {
  if (error_) std::rethrow_exception(error_);
  if (stopped()) throw Cancelled();
}

}  // namespace lanteri
