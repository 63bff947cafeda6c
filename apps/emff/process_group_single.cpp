// emff: one process; ensembles run on its threads.
#include "commands.hpp"

namespace emff::cli {

std::unique_ptr<ensemble::ProcessGroup> make_process_group(int&, char**&) { return ensemble::single_process(); }

const char* executable_name() { return "emff"; }

}  // namespace emff::cli
