/* The supervisor's lock states that the compiled period reads and writes (period.c), one
   definition for the C: tracking/supervisor.py's TRACK and HELD are the Python ones, and
   _kalman exports these as TRACK_STATE and HELD_STATE so that the two are held equal
   (Supervisor._compiled_plan takes no compiled period where they differ;
   tests/test_paper_period.py asserts them equal). The supervisor's other states (COAST 1,
   SEARCH 2, FIT 3) it never writes: a held period's own (_held_from) it puts back, and any
   but TRACK it leaves to the Python; 5 is taken too, by the
   trace alone (supervisor.py's HELD_STILL: a HELD period while the belief holds the gimbal as
   a still gimbal, written by sim/end.py, never a supervisor's state): no new state here may
   use it. */
#ifndef UWOC_LOCK_STATES_H
#define UWOC_LOCK_STATES_H
#define UWOC_LOCK_TRACK 0
#define UWOC_LOCK_HELD 4
#endif
