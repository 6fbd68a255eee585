//! Routing: candidate paths on the road graph, a synthesized drive along each, energy
//! scoring and ranking.
