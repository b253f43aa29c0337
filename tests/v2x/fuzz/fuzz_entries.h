// Fuzz entry points for the V2X decoders, shared by the libFuzzer targets (tools/fuzz.sh) and
// the corpus / regression replay in the normal test suite (test_fuzz_corpus.cpp). Each one must
// never crash, hang or read out of bounds on any input, and checks properties a correct decoder
// has: what decodes re-encodes to the same bytes and decodes again to the same encoding; an
// accepted CAM has a finite position inside the configured range. A violated property aborts
// (libFuzzer reports it as a crash).
#pragma once

#include <cstddef>
#include <cstdint>

namespace p2cws::v2x::fuzz {

void FuzzCamDecoder(const uint8_t* data, size_t size);       // DecodeCam on a raw UPER PDU
void FuzzGnBtp(const uint8_t* data, size_t size);            // GN/BTP parser (raw and Ethernet)
void FuzzCamReceiver(const uint8_t* data, size_t size);      // the whole receive path
void FuzzDenmCpmDecoders(const uint8_t* data, size_t size);  // DecodeDenm / DecodeCpm
// DecodeMapem / DecodeSpatem, the phase prediction and the MAPEM -> site conversion.
void FuzzMapemSpatemDecoders(const uint8_t* data, size_t size);

}  // namespace p2cws::v2x::fuzz
