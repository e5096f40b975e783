#pragma once
// Process-wide shutdown request set by SIGINT/SIGTERM, polled by every node's main loop.
namespace toro {

/// Installs SIGINT/SIGTERM handlers that set the shutdown flag (async-signal-safe). Call once at start-up.
void installShutdownHandlers();
/// True once SIGINT or SIGTERM arrived or requestShutdown() was called. Real-time safe.
bool shutdownRequested() noexcept;
/// Asks the main loop to stop (e.g. on an OP_STOP request).
void requestShutdown() noexcept;

}  // namespace toro
