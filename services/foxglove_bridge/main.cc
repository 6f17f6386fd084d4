// iac-foxglove-bridge: the run, live, for Foxglove (docs/foxglove.md).
#include "common/dds/service.h"
#include "services/foxglove_bridge/bridge.h"

int main(int argc, char** argv) {
  iac::svc::BridgeOptions bo;
  return iac::dds::ServiceMain(
      argc, argv, "foxglove_bridge",
      "iac-foxglove-bridge: serves every DDS topic of the run over the Foxglove WebSocket\n"
      "protocol (foxglove.websocket.v1), one channel per topic, as the CDR bytes DDS\n"
      "carried with the recorder's omgidl schema (docs/foxglove.md). An observer: no\n"
      "service waits for it, and a slow client only loses its own oldest messages.\n"
      "Done once every role of --stack reports done, or on SIGINT/SIGTERM.",
      [&](CLI::App& app) {
        app.add_option("--host", bo.server.host, "the address to listen on")->capture_default_str();
        app.add_option("--port", bo.server.port, "the TCP port to listen on (0: any free one)")
            ->capture_default_str();
        app.add_option("--client-queue", bo.server.queue,
                       "messages waiting for one client at most; beyond, its oldest are dropped "
                       "and counted")
            ->capture_default_str();
        app.add_option("--socket-kib", bo.server.socket_kib,
                       "KiB on their way to one client at most (the WebSocket buffer, and the "
                       "socket's send buffer)")
            ->capture_default_str();
        app.add_flag("--best-effort", bo.best_effort,
                     "subscribe best effort: never acknowledges, may miss samples");
      },
      [&](const iac::dds::ServiceOptions& o, const iac::Experiment& e) {
        iac::svc::ValidateBridgeOptions(bo);  // before DDS starts: exit 2
        return std::make_unique<iac::svc::FoxgloveBridge>(o, e, bo);
      });
}
