-- The continuation start design (docs/optimiser.md, "Continuation"): a condition of a
-- continuation sweep keeps its level and how far its starts have come (`awaiting` its
-- neighbours' results, `seeded` from them, `probing` from its own probe's balanced point, or the
-- `full` design); NULL in every other sweep. A job started from a given point keeps it as JSON
-- (`[f, Phi, Theta, gamma, E, Phi0, Theta0, tau]`, user units), or `"probe"` for the start that
-- its condition's probe finds; NULL for a start of the sweep's own design, made from its index.
ALTER TABLE conditions ADD COLUMN continuation_level BIGINT;
ALTER TABLE conditions ADD COLUMN continuation_stage TEXT;
ALTER TABLE jobs ADD COLUMN start_json TEXT;
