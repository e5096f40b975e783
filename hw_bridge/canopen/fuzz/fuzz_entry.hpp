#pragma once
// Fuzz entry point shared by the libFuzzer target (can_frame_fuzz) and the corpus replay test.
// Input: a sequence of records [selector u8][can_id u32 LE][len u8][flags u8][len payload bytes]
// (payload truncated at the end of the input). Every record becomes a raw canfd_frame (len not
// sanitised: decoders must cope) fed to every decoder and to a fresh Cia402Drive device model.
// Decoders are checked against re-encoding (round trips); a violated invariant calls abort().
#include <cstddef>
#include <cstdint>

namespace toro::canopen::fuzz {
int frameFuzzOne(const uint8_t* data, std::size_t size);
}
