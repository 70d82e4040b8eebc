#pragma once
// A short digest of what a domain computes, so the processes of one session
// can check they loaded the same domain: the same map, model file and options
// (docs/protocol.md). It hashes the domain's name, feature names, Θ, default
// θ and feature ranges, and the trajectories of a fixed probe (two plans and
// three random rollouts in the default environment and in the middle of Θ):
// a worker loaded with another map, another VAE or other planner settings
// plans other trajectories and so has another fingerprint, while two configs
// that spell the same defaults differently agree.

#include <string>

#include "common/domain.h"

namespace cred {

// 16 hexadecimal digits (FNV-1a, 64 bit: a check against mistakes, not a
// cryptographic digest). Deterministic; costs a few plans.
std::string DomainFingerprint(const Domain& domain);

}  // namespace cred
