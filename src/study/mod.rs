//! Studies of the method against the tank, whose answers are known: the gap-bench's cases
//! (the truth generator's kinds and ranges, the withheld labels) and its scoring, and the
//! catalog's equivalent of a tank effect where no closed form maps one onto the other. Above
//! `truth` and `ident`, which it pits against each other; below `report`, which draws it.

pub mod bench;
pub mod equivalent;
pub mod gap_bench;
