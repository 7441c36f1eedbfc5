// Whether mpirun started this process, from the launcher's environment (Open MPI's
// OMPI_COMM_WORLD_SIZE, or PMI_SIZE of Hydra-style launchers), without linking MPI.
#pragma once

#include <algorithm>
#include <cstdlib>

namespace gpcomp::tools {

// The job's process count, or 0 when no MPI launcher started this process; 1 under a PMIx
// launcher that gives only the rank (PMIX_RANK), whose size MPI_Comm_size then tells.
inline int launched_processes() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE"}) {
    if (const char* value = std::getenv(name); value && *value) return std::max(1, std::atoi(value));
  }
  return std::getenv("PMIX_RANK") ? 1 : 0;
}

}  // namespace gpcomp::tools
