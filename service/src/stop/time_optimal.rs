//! The robust time-optimal path-consistent stop (free timing law, discretised in γ, a convex program solved by clarabel): the physical reference.
