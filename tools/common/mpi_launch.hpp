// Whether mpirun started this process, from the launcher's environment (Open MPI's
// OMPI_COMM_WORLD_SIZE, or PMI_SIZE of Hydra-style launchers), without linking MPI; and the job
// type the tools pass around, MpiRowSplit in a GPCOMP_MPI build, else a stand-in never made (the
// tools hold a null pointer to it), so that their code reads the same in both builds.
#pragma once

#include <algorithm>
#include <cstdlib>
#include <functional>
#include <optional>
#include <string>

#ifdef GPCOMP_WITH_MPI
#include "common/cli_main.hpp"
#include "common/mpi_row_split.hpp"
#endif

namespace gpcomp::tools {

#ifdef GPCOMP_WITH_MPI
using MpiJob = MpiRowSplit;
#else
struct MpiJob {
  int process() const { return 0; }
  int processes() const { return 1; }
};
#endif

// The job this process belongs to, for main(): MPI_Init to MPI_Finalize when mpirun started it in
// a GPCOMP_MPI build (get() is then the job), nothing otherwise (get() is nullptr).
class LaunchedJob {
 public:
#ifdef GPCOMP_WITH_MPI
  LaunchedJob(int* argc, char*** argv) : session_(argc, argv) {
    if (session_.active()) job_.emplace();
  }
  const MpiJob* get() const { return job_ ? &*job_ : nullptr; }

 private:
  MpiSession session_;
  std::optional<MpiJob> job_;
#else
  LaunchedJob(int*, char***) {}
  const MpiJob* get() const { return nullptr; }
#endif
};

// run(), or in a job of K > 1 processes run_in_job(tool, job, run) (mpi_row_split.hpp: how an
// error ends the job).
inline int run_in_this_job(const std::string& tool, const MpiJob* job, const std::function<int()>& run) {
#ifdef GPCOMP_WITH_MPI
  if (job && job->processes() > 1) return run_in_job(tool, *job, run);
#else
  (void)tool;
  (void)job;
#endif
  return run();
}

// The first process of a job (or the only one) prints and writes; the others only compute.
inline bool speaks(const MpiJob* job) { return !job || job->process() == 0; }

// run_command_line for a tool that may run under mpirun: run() in this job (run_in_this_job),
// help, version and errors from the first process only.
inline int run_job_command_line(CLI::App& app, const std::string& tool, int argc, char** argv, const MpiJob* job,
                                const std::function<int()>& run) {
  return run_command_line(app, tool, argc, argv, [&] { return run_in_this_job(tool, job, run); }, speaks(job));
}

// The job's process count, or 0 when no MPI launcher started this process; 1 under a PMIx
// launcher that gives only the rank (PMIX_RANK), whose size MPI_Comm_size then tells.
inline int launched_processes() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"}) {
    if (const char* value = std::getenv(name); value && *value) return std::max(1, std::atoi(value));
  }
  return std::getenv("PMIX_RANK") ? 1 : 0;
}

}  // namespace gpcomp::tools
