#include "gateway_limits.h"

#include <nlohmann/json.hpp>

namespace posetree::web {

GatewayLimits parse_limits_json(const std::string& json) {
  const nlohmann::json j = nlohmann::json::parse(json);
  GatewayLimits limits;
  limits.max_message_bytes = j.value("max_message_bytes", limits.max_message_bytes);
  limits.max_k = j.value("max_k", limits.max_k);
  limits.max_list = j.value("max_list", limits.max_list);
  limits.max_recluster = j.value("max_recluster", limits.max_recluster);
  limits.from_daemon = true;
  return limits;
}

}  // namespace posetree::web
