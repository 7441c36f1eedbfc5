// Independent tasks spread over the processes of a job (gp-cv under mpirun): process r of K runs
// the tasks t with t mod K == r, and share() then hands every process's results, as bytes, to
// every process, so that each ends with all of them. Tasks are dealt round-robin because
// cross_validate's tasks are listed kernel by kernel, and neighbours cost alike.
//
// An MPI job implements it (tools/common/mpi_row_split.hpp); with no TaskSplit, one process runs
// every task. share() is collective: every process calls it once per use, in the same order.
// Owned by the caller, which keeps it alive while it is used.
#pragma once

#include <string>
#include <vector>

namespace gpcomp::train {

class TaskSplit {
 public:
  virtual ~TaskSplit() = default;
  virtual int process() const = 0;    // 0 .. processes() - 1
  virtual int processes() const = 0;  // K

  // Every process's `mine`, indexed by process, on every process.
  virtual std::vector<std::string> share(const std::string& mine) const = 0;

  // The process that runs `task`, and whether this one does.
  int runner(long long task) const { return static_cast<int>(task % processes()); }
  bool runs(long long task) const { return runner(task) == process(); }
};

}  // namespace gpcomp::train
