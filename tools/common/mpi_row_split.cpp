#include "common/mpi_row_split.hpp"

#include <algorithm>
#include <chrono>
#include <climits>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <thread>

#include "gpcomp/runtime/error.hpp"
#include "gpcomp/table/csv.hpp"

#include "common/fit_flags.hpp"
#include "common/mpi_launch.hpp"

namespace gpcomp::tools {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::VectorXd;

using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

constexpr int kChainTag = 17;

int as_count(std::size_t n, const char* what) {
  if (n > static_cast<std::size_t>(INT_MAX)) {
    throw Error(ErrorCode::usage, std::string("MPI: ") + what + " of " + std::to_string(n) +
                                      " items is more than one message holds; use more processes");
  }
  return static_cast<int>(n);
}

void check(int status, const char* call) {
  if (status != MPI_SUCCESS) throw Error(ErrorCode::numerical, std::string("MPI: ") + call + " failed");
}

// Every process's item count, exchanged as 64-bit numbers so that every process checks the same
// sizes against MPI's int counts (and fails alike), and where each part starts when the parts are
// stacked in process order, in units of `unit` items: what MPI_Allgatherv takes. With `grow_unit`,
// the unit doubles until the counts fit (each part is then padded to whole units).
struct GatherLayout {
  std::vector<unsigned long long> sizes;  // items per process
  std::vector<int> counts, offsets;       // in units
  std::size_t unit = 1, total_units = 0;
};
GatherLayout gather_layout(std::size_t items, MPI_Comm comm, int processes, std::size_t unit, bool grow_unit,
                           const char* what) {
  GatherLayout layout;
  const unsigned long long mine = items;
  layout.sizes.resize(static_cast<std::size_t>(processes));
  check(MPI_Allgather(&mine, 1, MPI_UNSIGNED_LONG_LONG, layout.sizes.data(), 1, MPI_UNSIGNED_LONG_LONG, comm),
        "MPI_Allgather");
  const auto units_of = [&](unsigned long long n) { return static_cast<std::size_t>((n + unit - 1) / unit); };
  const auto total_units = [&] {
    std::size_t total = 0;
    for (const unsigned long long n : layout.sizes) total += units_of(n);
    return total;
  };
  while (grow_unit && total_units() > static_cast<std::size_t>(INT_MAX)) unit *= 2;
  layout.unit = unit;
  layout.counts.resize(static_cast<std::size_t>(processes));
  layout.offsets.resize(static_cast<std::size_t>(processes));
  for (std::size_t r = 0; r < layout.sizes.size(); ++r) {
    layout.counts[r] = as_count(units_of(layout.sizes[r]), what);
    layout.offsets[r] = as_count(layout.total_units, what);
    layout.total_units += units_of(layout.sizes[r]);
  }
  as_count(layout.total_units, what);
  return layout;
}

}  // namespace

MpiSession::MpiSession(int* argc, char*** argv) {
  active_ = launched_processes() > 0;
  // Funneled: the tools' worker threads never call MPI, only the main thread does.
  int provided = 0;
  if (active_) MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided);
}
MpiSession::~MpiSession() {
  if (active_) MPI_Finalize();
}

MpiRowSplit::MpiRowSplit(MPI_Comm comm) : comm_(comm) {
  MPI_Comm_rank(comm_, &rank_);
  MPI_Comm_size(comm_, &size_);
}

int MpiRowSplit::processes_on_this_machine() const {
  MPI_Comm local;
  MPI_Comm_split_type(comm_, MPI_COMM_TYPE_SHARED, rank_, MPI_INFO_NULL, &local);
  int count = 1;
  MPI_Comm_size(local, &count);
  MPI_Comm_free(&local);
  return count;
}

Index MpiRowSplit::total(Index local) const {
  long long mine = static_cast<long long>(local), sum = 0;
  check(MPI_Allreduce(&mine, &sum, 1, MPI_LONG_LONG, MPI_SUM, comm_), "MPI_Allreduce");
  return static_cast<Index>(sum);
}

VectorXd MpiRowSplit::sum_groups(const Eigen::Ref<const MatrixXd>& partials, int) const {
  const int length = as_count(static_cast<std::size_t>(partials.rows()), "a group sum");
  VectorXd sum = VectorXd::Zero(partials.rows());
  Index first = 0;
  if (rank_ == 0) {
    if (partials.cols() > 0) {
      sum = partials.col(0);
      first = 1;
    }
  } else {
    check(MPI_Recv(sum.data(), length, MPI_DOUBLE, rank_ - 1, kChainTag, comm_, MPI_STATUS_IGNORE), "MPI_Recv");
  }
  for (Index g = first; g < partials.cols(); ++g) sum += partials.col(g);
  if (rank_ + 1 < size_) {
    check(MPI_Send(sum.data(), length, MPI_DOUBLE, rank_ + 1, kChainTag, comm_), "MPI_Send");
  }
  check(MPI_Bcast(sum.data(), length, MPI_DOUBLE, size_ - 1, comm_), "MPI_Bcast");
  const std::uint64_t moved = 8ull * static_cast<std::uint64_t>(length) *
                              ((rank_ > 0 ? 1 : 0) + (rank_ + 1 < size_ ? 1 : 0) + 1);  // chain in, chain out, broadcast
  sum_bytes_ += moved;
  bytes_ += moved;
  return sum;
}

void MpiRowSplit::min_max(VectorXd& low, VectorXd& high) const {
  const int length = as_count(static_cast<std::size_t>(low.size()), "a range");
  check(MPI_Allreduce(MPI_IN_PLACE, low.data(), length, MPI_DOUBLE, MPI_MIN, comm_), "MPI_Allreduce");
  check(MPI_Allreduce(MPI_IN_PLACE, high.data(), length, MPI_DOUBLE, MPI_MAX, comm_), "MPI_Allreduce");
}

std::vector<std::string> MpiRowSplit::share(const std::string& mine) const {
  // In units of at least 8 bytes, more when the whole exceeds MPI's int count of units (a large
  // exact model per task), so that any size goes in one call.
  const GatherLayout layout = gather_layout(mine.size(), comm_, size_, 8, true, "the task results");
  MPI_Datatype unit;
  check(MPI_Type_contiguous(static_cast<int>(layout.unit), MPI_BYTE, &unit), "MPI_Type_contiguous");
  check(MPI_Type_commit(&unit), "MPI_Type_commit");
  std::string padded = mine;
  padded.resize(static_cast<std::size_t>(layout.counts[static_cast<std::size_t>(rank_)]) * layout.unit, '\0');
  std::string received(layout.total_units * layout.unit, '\0');
  const int status = MPI_Allgatherv(padded.data(), layout.counts[static_cast<std::size_t>(rank_)], unit,
                                    received.data(), layout.counts.data(), layout.offsets.data(), unit, comm_);
  MPI_Type_free(&unit);
  check(status, "MPI_Allgatherv");
  bytes_ += padded.size() + received.size();
  std::vector<std::string> each;
  for (std::size_t r = 0; r < layout.sizes.size(); ++r) {
    each.push_back(received.substr(static_cast<std::size_t>(layout.offsets[r]) * layout.unit,
                                   static_cast<std::size_t>(layout.sizes[r])));
  }
  return each;
}

int run_in_job(const std::string& tool, const MpiRowSplit& job, const std::function<int()>& run) {
  try {
    return run();
  } catch (const AgreedError&) {
    throw;
  } catch (const std::exception& e) {
    const bool first = job.process() == 0;
    if (!first) std::this_thread::sleep_for(std::chrono::seconds(2));
    std::cerr << tool << ": error" << (first ? "" : " (process " + std::to_string(job.process()) + ")") << ": "
              << with_flag_names(std::string(e.what())) << '\n' << std::flush;
    const auto* error = dynamic_cast<const Error*>(&e);
    MPI_Abort(job.comm(), error ? error->exit_code() : 1);
  }
  return 1;  // not reached: MPI_Abort does not return
}

MatrixXd MpiRowSplit::gather_rows(const Eigen::Ref<const MatrixXd>& local) const {
  const Index cols = local.cols();
  const GatherLayout layout = gather_layout(static_cast<std::size_t>(local.size()), comm_, size_, 1, false, "a gather");
  const RowMajor send = local;
  RowMajor received(cols > 0 ? static_cast<Index>(layout.total_units) / cols : 0, cols);
  check(MPI_Allgatherv(send.data(), static_cast<int>(send.size()), MPI_DOUBLE, received.data(), layout.counts.data(),
                       layout.offsets.data(), MPI_DOUBLE, comm_),
        "MPI_Allgatherv");
  bytes_ += 8ull * layout.total_units;
  return received;
}

void MpiRowSplit::broadcast(Eigen::Ref<MatrixXd> values) const {
  MatrixXd copy = values;  // contiguous whatever the Ref's strides
  check(MPI_Bcast(copy.data(), as_count(static_cast<std::size_t>(copy.size()), "a broadcast"), MPI_DOUBLE, 0, comm_),
        "MPI_Bcast");
  bytes_ += 8ull * static_cast<std::uint64_t>(copy.size());
  values = copy;
}

void MpiRowSplit::rethrow_first_failure(int failed, ErrorCode code, const std::string& message) const {
  const int mine = failed ? rank_ : size_;
  int first = size_;
  MPI_Allreduce(&mine, &first, 1, MPI_INT, MPI_MIN, comm_);
  if (first == size_) return;
  int packed[2] = {static_cast<int>(code), static_cast<int>(message.size())};
  MPI_Bcast(packed, 2, MPI_INT, first, comm_);
  std::string text = rank_ == first ? message : std::string(static_cast<std::size_t>(packed[1]), '\0');
  MPI_Bcast(text.data(), packed[1], MPI_CHAR, first, comm_);
  throw AgreedError(static_cast<ErrorCode>(packed[0]), text);
}

train::Dataset read_split_dataset(const std::string& path, const std::vector<std::string>& inputs,
                                  const std::vector<std::string>& outputs, Index block_rows, const MpiRowSplit& split) {
  const int rank = split.process(), size = split.processes();
  std::vector<std::string> columns = inputs;
  columns.insert(columns.end(), outputs.begin(), outputs.end());

  // Process 0 reads the header; everyone gets its layout.
  table::CsvLayout layout;
  std::vector<table::ColumnSpelling> respelled;  // process 0's, for the note it prints
  split.agree([&] {
    if (rank == 0) {
      train::check_dataset_request(path, inputs, outputs);
      layout = table::read_csv_layout(path);
      // No lines: checks the names are there.
      respelled = table::parse_csv_lines({}, path, layout, columns, layout.header_line + 1).respelled;
    }
  });
  {
    std::string fields;
    for (const std::string& f : layout.fields) fields.append(f).push_back('\n');
    unsigned long long numbers[4] = {layout.header_line, layout.data_begin, layout.file_size, fields.size()};
    MPI_Bcast(numbers, 4, MPI_UNSIGNED_LONG_LONG, 0, split.comm());
    fields.resize(numbers[3]);
    MPI_Bcast(fields.data(), static_cast<int>(numbers[3]), MPI_CHAR, 0, split.comm());
    layout.header_line = numbers[0], layout.data_begin = numbers[1], layout.file_size = numbers[2];
    layout.fields.clear();
    std::istringstream names(fields);
    for (std::string f; std::getline(names, f);) layout.fields.push_back(f);
  }

  // Each process its byte range; line numbers from the '\n's of the ranges before it.
  std::string bytes;
  split.agree([&] {
    const auto [begin, end] = table::csv_part(path, layout, rank, size);
    bytes = table::read_file_range(path, begin, end);
  });
  unsigned long long lines = static_cast<unsigned long long>(std::count(bytes.begin(), bytes.end(), '\n')), before = 0;
  MPI_Exscan(&lines, &before, 1, MPI_UNSIGNED_LONG_LONG, MPI_SUM, split.comm());
  if (rank == 0) before = 0;  // MPI_Exscan leaves rank 0's result undefined
  table::CsvColumns csv;
  split.agree([&] { csv = table::parse_csv_lines(bytes, path, layout, columns, layout.header_line + 1 + before); });
  bytes = std::string();

  const Index n = split.total(csv.values.rows());
  split.agree([&] {
    if (n < 1) {
      throw Error(ErrorCode::too_few_rows, path + ":" + std::to_string(layout.header_line) +
                                               ": needs at least 1 row, found 0 (no data rows after the header on line " +
                                               std::to_string(layout.header_line) + ")");
    }
  });
  const train::RowGroups groups = train::row_groups(n, block_rows);
  split.agree([&] { train::check_process_count(groups, size); });

  // Move rows so that each process holds its row groups: rows [first, first + count) read here
  // go to whichever processes own them.
  long long count = csv.values.rows(), first = 0;
  MPI_Exscan(&count, &first, 1, MPI_LONG_LONG, MPI_SUM, split.comm());
  if (rank == 0) first = 0;
  const Index width = csv.values.cols();
  std::vector<int> send_counts(static_cast<std::size_t>(size), 0), send_offsets(static_cast<std::size_t>(size), 0);
  std::vector<int> receive_counts(static_cast<std::size_t>(size), 0), receive_offsets(static_cast<std::size_t>(size), 0);
  split.agree([&] {
    for (int q = 0; q < size; ++q) {
      const train::GroupRange own = train::owned_groups(groups, q, size);
      const long long lo = std::max<long long>(first, own.first_row), hi = std::min<long long>(first + count, own.last_row);
      const long long rows_to_q = std::max<long long>(0, hi - lo);
      send_counts[static_cast<std::size_t>(q)] = as_count(static_cast<std::size_t>(rows_to_q * width), "a row exchange");
      send_offsets[static_cast<std::size_t>(q)] = as_count(static_cast<std::size_t>(std::max<long long>(0, lo - first) * width),
                                                           "a row exchange");
    }
  });
  MPI_Alltoall(send_counts.data(), 1, MPI_INT, receive_counts.data(), 1, MPI_INT, split.comm());
  const train::GroupRange own = train::held_groups(n, block_rows, split);
  RowMajor send, mine;
  split.agree([&] {
    std::size_t received = 0;
    for (int q = 0; q < size; ++q) {
      receive_offsets[static_cast<std::size_t>(q)] = as_count(received, "a row exchange");
      received += static_cast<std::size_t>(receive_counts[static_cast<std::size_t>(q)]);
    }
    send = csv.values;
    csv = table::CsvColumns();
    mine.resize(own.rows(), width);
    if (static_cast<std::size_t>(mine.size()) != received) {
      throw Error(ErrorCode::numerical, "MPI: row exchange gave " + std::to_string(received) + " numbers, expected " +
                                            std::to_string(mine.size()));
    }
  });
  MPI_Alltoallv(send.data(), send_counts.data(), send_offsets.data(), MPI_DOUBLE, mine.data(), receive_counts.data(),
                receive_offsets.data(), MPI_DOUBLE, split.comm());

  train::Dataset data;
  data.input_names = inputs;
  data.output_names = outputs;
  data.inputs = mine.leftCols(static_cast<Index>(inputs.size()));
  data.outputs = mine.rightCols(static_cast<Index>(outputs.size()));
  data.source = path;
  data.respelled = std::move(respelled);
  return data;
}

}  // namespace gpcomp::tools
