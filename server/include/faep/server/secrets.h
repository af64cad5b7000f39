// Unguessable session ids and secrets, and the comparison of secrets and tokens in constant time.
#pragma once

#include <string>

namespace faep::server {

// 128 random bits (std::random_device: the kernel's generator) as 32 lowercase hex digits.
std::string randomHex128();

// Whether a == b, in a time that depends only on the lengths (not on where they differ).
bool constantTimeEquals(const std::string& a, const std::string& b);

}  // namespace faep::server
