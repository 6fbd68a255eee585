//! Velocity synthesis: the stop-to-stop hill model and the 9- and 7-region corner models
//! (thesis §2.4, §3.5; MODEL.md §2). Pure functions: no I/O.
