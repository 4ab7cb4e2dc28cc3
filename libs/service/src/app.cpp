#include "bftsmpc/service/app.hpp"

namespace bftsmpc::service {

void add_service_options(CLI::App& app, ServiceArgs& args) {
  app.add_option("--config", args.config_path, "the service's YAML config file (docs/services.md)")->required();
  app.add_option("--transport", args.transport,
                 "DDS backend: fastdds | cyclonedds (default: $BFTSMPC_TRANSPORT, then the config)");
  app.add_option("--domain", args.domain, "DDS domain id 0..101 (default: $BFTSMPC_DOMAIN_ID, then the config)")
      ->check(CLI::Range(0, 101));
  app.add_option("--log-level", args.log_level, "trace | debug | info | warn | error | critical | off");
}

}  // namespace bftsmpc::service
