// emff-mpi: the ranks of an MPI job (mpirun, srun). Rank 0 keeps the journal and writes every output; the other ranks
// send it their records as they finish. Only the main thread of each rank calls MPI (MPI_THREAD_FUNNELED); the tasks
// run on a thread pool beside it.
#include <fmt/format.h>
#include <mpi.h>

#include <chrono>
#include <condition_variable>
#include <deque>
#include <exception>
#include <filesystem>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "commands.hpp"
#include "emff/control/riccati.hpp"
#include "emff/ensemble/parallel_for.hpp"
#include "emff/io/output_error.hpp"
#include "emff/sim/cancellation.hpp"
#include "emff/sim/cvode_integrator.hpp"

namespace emff::cli {
namespace {

constexpr int kTagRecord = 1;  // payload: one record line
constexpr int kTagDone = 2;    // payload: "" (finished), "C<message>" (cancelled) or "E<message>" (failed)

class MpiProcessGroup final : public ensemble::ProcessGroup {
 public:
  MpiProcessGroup(int& argc, char**& argv) {
    int provided = 0;
    if (MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS) {
      throw std::runtime_error("MPI_Init_thread failed");
    }
    if (provided < MPI_THREAD_FUNNELED) {
      MPI_Finalize();
      throw std::runtime_error("this MPI library cannot run threads beside MPI (MPI_THREAD_FUNNELED)");
    }
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
  }
  ~MpiProcessGroup() override { MPI_Finalize(); }

  bool all_ok(bool ok) override {
    int mine = ok ? 1 : 0, all = 0;
    MPI_Allreduce(&mine, &all, 1, MPI_INT, MPI_LAND, MPI_COMM_WORLD);
    return all == 1;
  }

  [[nodiscard]] int rank() const override { return rank_; }
  [[nodiscard]] int size() const override { return size_; }

  std::optional<std::vector<long>> broadcast(const std::optional<std::vector<long>>& from_rank0) override {
    long long count = rank_ == 0 ? (from_rank0 ? static_cast<long long>(from_rank0->size()) : -1) : 0;
    MPI_Bcast(&count, 1, MPI_LONG_LONG, 0, MPI_COMM_WORLD);
    if (count < 0) return std::nullopt;
    std::vector<long> values = rank_ == 0 ? *from_rank0 : std::vector<long>(static_cast<std::size_t>(count));
    if (count > 0) MPI_Bcast(values.data(), static_cast<int>(count), MPI_LONG, 0, MPI_COMM_WORLD);
    return values;
  }

  void run(std::span<const long> share, int threads, const ensemble::TaskFunction& task,
           const ensemble::RecordSink& sink) override {
    std::mutex mutex;
    std::condition_variable ready;
    std::deque<std::string> outbox;
    bool local_done = false;
    std::exception_ptr local_failure;
    std::jthread worker([&] {
      try {
        ensemble::parallel_for(share, threads, [&](long index) {
          std::string line = task(index);
          const std::lock_guard<std::mutex> lock(mutex);
          outbox.push_back(std::move(line));
          ready.notify_one();
        });
      } catch (...) {
        local_failure = std::current_exception();
      }
      const std::lock_guard<std::mutex> lock(mutex);
      local_done = true;
      ready.notify_one();
    });

    std::string remote_failure;
    char remote_kind = 0;
    int remote_done = 0;
    std::exception_ptr sink_failure;  // rank 0 keeps receiving after it, so that no rank is left blocked in a send
    auto deliver = [&](const std::string& line) {
      if (sink_failure) return;
      try {
        sink(line);
      } catch (...) {
        sink_failure = std::current_exception();
      }
    };
    while (true) {
      std::deque<std::string> batch;
      bool finished = false;
      {
        std::unique_lock<std::mutex> lock(mutex);
        ready.wait_for(lock, std::chrono::milliseconds(rank_ == 0 ? 2 : 20),
                       [&] { return !outbox.empty() || local_done; });
        batch.swap(outbox);
        finished = local_done && outbox.empty();
      }
      if (rank_ == 0) {
        for (const std::string& line : batch) deliver(line);
        receive_remote(deliver, remote_done, remote_failure, remote_kind);
        if (finished && remote_done == size_ - 1) break;
      } else {
        for (const std::string& line : batch) send(kTagRecord, line);
        if (finished) {
          send(kTagDone, local_failure ? failure_status(local_failure) : std::string());
          break;
        }
      }
    }
    worker.join();
    if (local_failure) std::rethrow_exception(local_failure);
    if (sink_failure) std::rethrow_exception(sink_failure);
    switch (remote_kind) {
      case 0:
        return;
      case 'C':
        throw sim::Cancelled(remote_failure);
      case 'B':
        throw std::invalid_argument(remote_failure);
      case 'O':
        throw io::OutputError(remote_failure);
      case 'N':
        throw NumericalFailure(remote_failure);
      default:
        throw std::runtime_error(remote_failure);
    }
  }

 private:
  void send(int tag, const std::string& text) {
    MPI_Send(text.data(), static_cast<int>(text.size()), MPI_CHAR, 0, tag, MPI_COMM_WORLD);
  }

  /// A failure as one status text: its class as one letter (C cancelled, B bad input, O I/O, N numerical, E other),
  /// so that rank 0 exits with the code the failing rank would have.
  static std::string failure_status(const std::exception_ptr& failure) {
    try {
      std::rethrow_exception(failure);
    } catch (const sim::Cancelled& e) {
      return std::string("C") + e.what();
    } catch (const io::ScenarioError& e) {
      return std::string("B") + e.what();
    } catch (const std::invalid_argument& e) {
      return std::string("B") + e.what();
    } catch (const io::OutputError& e) {
      return std::string("O") + e.what();
    } catch (const std::filesystem::filesystem_error& e) {
      return std::string("O") + e.what();
    } catch (const NumericalFailure& e) {
      return std::string("N") + e.what();
    } catch (const sim::IntegrationError& e) {
      return std::string("N") + e.what();
    } catch (const control::SlicotError& e) {
      return std::string("N") + e.what();
    } catch (const control::CareSolutionError& e) {
      return std::string("N") + e.what();
    } catch (const std::domain_error& e) {
      return std::string("N") + e.what();
    } catch (const std::exception& e) {
      return std::string("E") + e.what();
    } catch (...) {
      return "Eunknown failure";
    }
  }

  template <class Deliver>
  void receive_remote(const Deliver& sink, int& done, std::string& failure, char& kind) {
    while (true) {
      int waiting = 0;
      MPI_Status status;
      MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &waiting, &status);
      if (!waiting) return;
      int length = 0;
      MPI_Get_count(&status, MPI_CHAR, &length);
      std::string text(static_cast<std::size_t>(length), '\0');
      MPI_Recv(text.data(), length, MPI_CHAR, status.MPI_SOURCE, status.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      if (status.MPI_TAG == kTagRecord) {
        sink(text);
        continue;
      }
      ++done;
      if (!text.empty() && failure.empty()) {
        kind = text.front();
        failure = fmt::format("rank {}: {}", status.MPI_SOURCE, text.substr(1));
      }
    }
  }

  int rank_ = 0, size_ = 1;
};

}  // namespace

std::unique_ptr<ensemble::ProcessGroup> make_process_group(int& argc, char**& argv) {
  return std::make_unique<MpiProcessGroup>(argc, argv);
}

const char* executable_name() { return "emff-mpi"; }

}  // namespace emff::cli
