#include "capi_support.h"

namespace posetree::capi_test {

Handle::Handle(const char* path, std::uint32_t slots) {
  posetree_open_options options;
  posetree_open_options_init(&options);
  options.max_concurrent_queries = slots;
  const posetree_status status = posetree_open(path, &options, &index);
  INFO(posetree_last_message());
  REQUIRE(status == POSETREE_OK);
  REQUIRE(index != nullptr);
}

Reference::Reference(const char* path) {
  auto loaded = daemon::ServedIndex::load(path);
  REQUIRE(loaded.ok());
  index = std::move(loaded.value());
}

}  // namespace posetree::capi_test
