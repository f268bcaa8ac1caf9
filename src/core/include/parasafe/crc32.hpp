// zlib's CRC-32 (reflected, polynomial 0xEDB88320): the checksum of the classifier's weights file
// and of every bridge packet (docs/classifiers.md, docs/protocol.md).
#pragma once

#include <cstddef>
#include <cstdint>

namespace parasafe {

std::uint32_t crc32(const std::uint8_t* data, std::size_t n);

}  // namespace parasafe
