-- Each solution row carries a checksum of its stored values: the first 16 bytes of SHA-256 over
-- their exact bits, in hex, computed by the program (`SolutionValues::checksum` in
-- src/store/rows.rs), so that `db check` finds a value changed behind the store's back, by
-- solution id. NULL for a row stored before checksums; `db upgrade` gives it one.
ALTER TABLE solutions ADD COLUMN checksum TEXT;
