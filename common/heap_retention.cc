#include "common/heap_retention.h"

#include <malloc.h>

#include <stdexcept>

namespace cred {

void RetainFreedMemory() {
  // Setting either threshold by hand also stops glibc adjusting it.
  if (mallopt(M_MMAP_THRESHOLD, static_cast<int>(kRetainedBlockBytes)) != 1 ||
      mallopt(M_TRIM_THRESHOLD, static_cast<int>(kRetainedTopBytes)) != 1) {
    throw std::runtime_error("mallopt refused the heap retention thresholds");
  }
}

}  // namespace cred
