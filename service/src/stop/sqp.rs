//! The paper's stop-time search (SQP, at most 10 iterations, QP subproblems by clarabel), kept as a baseline.
