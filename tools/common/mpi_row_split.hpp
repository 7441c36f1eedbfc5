// The tools under mpirun (built with GPCOMP_MPI): an MPI job as gp-fit's RowSplit (rows split
// over the processes) and gp-cv's TaskSplit (fits spread over them), reading one CSV file between
// its processes, and how a job ends on an error.
//
// sum_groups forms the group-order sum as a chain: process 0 adds its groups' partials in order
// and sends the running sum to process 1, which adds its own and passes it on; the last process
// broadcasts the total. Each process sends and receives one vector of L numbers and receives one
// broadcast of L, whatever N is: 3 L doubles a call, L = M (M + 1) / 2 + M (1 + p) + ... for the
// sparse objective (sparse_gp.cpp). The chain's latency grows with K (one hop per process), which
// at L = 131 k doubles (M = 512) is ~0.1 ms a hop on a 10 GB/s link. MPI_Allreduce's tree or ring
// would be faster but leaves the order of the additions open, and with it the last bits.
//
// Every call is collective over the communicator; one MpiRowSplit per job, used by one thread.
#pragma once

#include <cstdint>
#include <exception>
#include <functional>
#include <string>
#include <vector>

#include <mpi.h>

#include "gpcomp/runtime/error.hpp"
#include "gpcomp/train/dataset.hpp"
#include "gpcomp/train/row_split.hpp"
#include "gpcomp/train/task_split.hpp"

namespace gpcomp::tools {

// MPI_Init on construction and MPI_Finalize on destruction, when mpirun started the process
// (mpi_launch.hpp); otherwise nothing, and the tool runs as one plain process.
class MpiSession {
 public:
  MpiSession(int* argc, char*** argv);
  ~MpiSession();
  bool active() const { return active_; }
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;

 private:
  bool active_ = false;
};

// An error every process of the job throws together (MpiRowSplit::agree): the tool reports it
// once and exits; any other error on one process ends the job (MPI_Abort).
class AgreedError : public Error {
 public:
  using Error::Error;
};

class MpiRowSplit final : public train::RowSplit, public train::TaskSplit {
 public:
  explicit MpiRowSplit(MPI_Comm comm = MPI_COMM_WORLD);

  MPI_Comm comm() const { return comm_; }
  int process() const override { return rank_; }
  int processes() const override { return size_; }
  Eigen::Index total(Eigen::Index local) const override;
  Eigen::VectorXd sum_groups(const Eigen::Ref<const Eigen::MatrixXd>& partials, int first_group) const override;
  void min_max(Eigen::VectorXd& low, Eigen::VectorXd& high) const override;
  Eigen::MatrixXd gather_rows(const Eigen::Ref<const Eigen::MatrixXd>& local) const override;
  void broadcast(Eigen::Ref<Eigen::MatrixXd> values) const override;
  std::vector<std::string> share(const std::string& mine) const override;  // MPI_Allgatherv

  // Processes of this job on this machine (for the default thread count).
  int processes_on_this_machine() const;

  // Payload bytes this process sent and received (sends, receives, broadcasts, gathers), in all
  // and in sum_groups calls alone (what each objective evaluation costs).
  std::uint64_t bytes_moved() const { return bytes_; }
  std::uint64_t group_sum_bytes() const { return sum_bytes_; }

  // Runs `step` on every process; if it throws on any, every process throws the error of the
  // lowest such rank (the earliest file position when reading) as an AgreedError, so that one
  // message is printed and every process exits with its code.
  template <class Step>
  void agree(Step&& step) const {
    int failed = 0;
    std::string message;
    ErrorCode code = ErrorCode::numerical;
    try {
      step();
    } catch (const Error& e) {
      failed = 1;
      code = e.code();
      message = e.what();
    } catch (const std::exception& e) {
      failed = 1;
      message = e.what();
    }
    rethrow_first_failure(failed, code, message);
  }

 private:
  void rethrow_first_failure(int failed, ErrorCode code, const std::string& message) const;

  MPI_Comm comm_;
  int rank_ = 0, size_ = 1;
  mutable std::uint64_t bytes_ = 0, sum_bytes_ = 0;
};

// Runs `run` as one process of the job `job` (K > 1). The processes work in step, so an error on
// one process (other than one every process agreed on, MpiRowSplit::agree) leaves the others
// waiting in a collective call, and it ends the job: process 0 prints "<tool>: error: ..."
// (another waits a moment first, so that the first one's message is the only one) and
// MPI_Abort ends every process with the error's exit code. Agreed errors are rethrown, for the
// tool's normal reporting.
int run_in_job(const std::string& tool, const MpiRowSplit& job, const std::function<int()>& run);

// This process's rows of a CSV file read by every process of `split`: each reads and parses only
// its own byte range of the file (csv_part; process 0 reads the header and broadcasts it); then
// rows move between neighbours so that each holds the rows of its row groups (row_split.hpp) for
// (N, block_rows). CSV errors name the file line, as a one-process read does. Collective.
train::Dataset read_split_dataset(const std::string& path, const std::vector<std::string>& inputs,
                                  const std::vector<std::string>& outputs, Eigen::Index block_rows,
                                  const MpiRowSplit& split);

}  // namespace gpcomp::tools
