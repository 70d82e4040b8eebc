#pragma once
// What every service executable does around its service: open the
// transport, run until SIGINT/SIGTERM, and turn exceptions into a clear
// message and exit status.

#include <functional>
#include <string>

#include "services/wire/cli.h"
#include "services/wire/transport.h"

namespace cred {

// Keeps freed memory for the process's next allocations (RetainFreedMemory),
// opens the LCM transport (flags.url, default udpm), starts its dispatch
// thread, runs body (which returns when the service should stop), stops.
// Returns the process exit status: 0, or 1 after printing the error.
int RunService(const std::string& name, const std::function<void(Transport&)>& body,
               const TransportFlags& flags);

// Blocks until SIGINT or SIGTERM arrives (installed by RunService).
void WaitForTerminationSignal();

}  // namespace cred
