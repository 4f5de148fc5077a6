#include "hair/check.h"

namespace hair::detail {

void throw_contract_error(const char* file, int line, const std::string& what) {
  throw ContractError(std::string(file) + ":" + std::to_string(line) + ": " + what);
}

}  // namespace hair::detail
