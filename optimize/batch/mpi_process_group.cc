// ProcessGroup over MPI_COMM_WORLD (OpenMPI from Debian, libopenmpi-dev).
//
// Debian's sequential MUMPS (libdmumps_seq, linked for Ipopt) exports dummy
// MPI_Comm_rank, MPI_Init, MPI_Finalize and MPI_Wtime, and the dynamic
// linker binds the process's calls to whichever library it loads first: in
// rowflow, the dummy, whose MPI_Comm_rank says 0 on every rank. So this
// file calls PMPI_Comm_rank and PMPI_Finalize (the profiling names, which
// every MPI provides), initializes with MPI_Init_thread and never calls
// MPI_Init or MPI_Wtime.
#include <mpi.h>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cstdlib>
#include <set>
#include <stdexcept>

#include "optimize/batch/process_group.h"

namespace rowflow::batch {

namespace {

// Rank 0 keeps the count; another rank asks with a kRequest message and
// waits for the kReply (the index, or -1: exhausted) without blocking.
// Every request is answered before rank 0 leaves the batch, so no message
// of one batch is left for the next.
class MpiDispenser final : public WorkDispenser {
 public:
  static constexpr int kRequest = 7101, kReply = 7102;
  MpiDispenser(long n, int rank, int size) : n_(n), rank_(rank), size_(size) {}
  ~MpiDispenser() override {
    if (waiting_) {
      MPI_Cancel(&reply_request_);
      MPI_Request_free(&reply_request_);
    }
  }
  Status Next(long* index) override {
    if (rank_ == 0) {
      Serve();
      if (next_ >= n_) {
        exhausted_ = true;
        return Status::kExhausted;
      }
      *index = next_++;
      return Status::kIndex;
    }
    if (exhausted_) return Status::kExhausted;
    if (!waiting_) {
      const long ask = 1;
      MPI_Send(&ask, 1, MPI_LONG, 0, kRequest, MPI_COMM_WORLD);
      MPI_Irecv(&reply_, 1, MPI_LONG, 0, kReply, MPI_COMM_WORLD, &reply_request_);
      waiting_ = true;
    }
    int done = 0;
    MPI_Test(&reply_request_, &done, MPI_STATUS_IGNORE);
    if (!done) return Status::kWait;
    waiting_ = false;
    if (reply_ < 0) {
      exhausted_ = true;
      return Status::kExhausted;
    }
    *index = reply_;
    return Status::kIndex;
  }
  void Serve() override {
    if (rank_ != 0) return;
    for (;;) {
      int flag = 0;
      MPI_Status status;
      MPI_Iprobe(MPI_ANY_SOURCE, kRequest, MPI_COMM_WORLD, &flag, &status);
      if (!flag) return;
      long ask = 0;
      MPI_Recv(&ask, 1, MPI_LONG, status.MPI_SOURCE, kRequest, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      long answer = -1;
      if (next_ < n_) {
        answer = next_++;
      } else {
        ++told_exhausted_;
      }
      MPI_Send(&answer, 1, MPI_LONG, status.MPI_SOURCE, kReply, MPI_COMM_WORLD);
    }
  }
  bool Finished() const override { return exhausted_ && (rank_ != 0 || told_exhausted_ == size_ - 1); }

 private:
  long n_, next_ = 0, reply_ = 0;
  int rank_, size_;
  int told_exhausted_ = 0;  // rank 0: ranks answered -1
  bool exhausted_ = false, waiting_ = false;
  MPI_Request reply_request_ = MPI_REQUEST_NULL;
};

class MpiProcessGroup final : public ProcessGroup {
 public:
  MpiProcessGroup(int* argc, char*** argv) {
    int initialized = 0;
    MPI_Initialized(&initialized);
    if (!initialized) {
      int provided = 0;
      // Only the main thread calls MPI; evaluation threads never do.
      if (MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS)
        throw std::runtime_error("MPI_Init_thread failed");
      owns_ = true;
    }
    PMPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
    MPI_Comm local;
    MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, rank_, MPI_INFO_NULL, &local);
    MPI_Comm_size(local, &local_size_);
    MPI_Comm_free(&local);
    char name[MPI_MAX_PROCESSOR_NAME];
    int length = 0;
    MPI_Get_processor_name(name, &length);
    const std::vector<std::string> hosts = AllGather(std::string(name, length));
    const std::set<std::string> distinct(hosts.begin(), hosts.end());
    describe_ = fmt::format("MPI: {} rank{} on {} host{} ({})", size_, size_ == 1 ? "" : "s", distinct.size(),
                            distinct.size() == 1 ? "" : "s", fmt::join(distinct, ", "));
  }
  ~MpiProcessGroup() override {
    if (owns_) PMPI_Finalize();
  }
  int rank() const override { return rank_; }
  int size() const override { return size_; }
  int local_size() const override { return local_size_; }
  std::string Describe() const override { return describe_; }
  void Barrier() const override { MPI_Barrier(MPI_COMM_WORLD); }
  std::unique_ptr<WorkDispenser> Dispense(long n) const override {
    return std::make_unique<MpiDispenser>(n, rank_, size_);
  }
  std::vector<std::string> AllGather(const std::string& mine) const override {
    // Counts first, then the bytes; a result larger than 2 GiB is refused.
    const long long n = static_cast<long long>(mine.size());
    std::vector<long long> sizes(size_);
    MPI_Allgather(&n, 1, MPI_LONG_LONG, sizes.data(), 1, MPI_LONG_LONG, MPI_COMM_WORLD);
    std::vector<int> counts(size_), offsets(size_);
    long long total = 0;
    for (int r = 0; r < size_; ++r) {
      offsets[r] = static_cast<int>(total);
      counts[r] = static_cast<int>(sizes[r]);
      total += sizes[r];
    }
    if (total > 2147483647LL)
      throw std::runtime_error(fmt::format("MPI all-gather of {} bytes: above the 2 GiB of one call", total));
    std::string all(static_cast<size_t>(total), '\0');
    MPI_Allgatherv(mine.data(), static_cast<int>(n), MPI_CHAR, all.data(), counts.data(), offsets.data(), MPI_CHAR,
                   MPI_COMM_WORLD);
    std::vector<std::string> out(size_);
    for (int r = 0; r < size_; ++r) out[r] = all.substr(offsets[r], counts[r]);
    return out;
  }

 private:
  int rank_ = 0, size_ = 1, local_size_ = 1;
  bool owns_ = false;
  std::string describe_;
};

}  // namespace

bool LaunchedByMpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"})
    if (std::getenv(v)) return true;
  return false;
}

std::unique_ptr<ProcessGroup> JoinProcessGroup(int* argc, char*** argv) {
  if (!LaunchedByMpi()) return std::make_unique<SingleProcess>();
  return std::make_unique<MpiProcessGroup>(argc, argv);
}

}  // namespace rowflow::batch
