/* The supervisor's lock states that the compiled period reads and writes (period.c), one
   definition for the C: tracking/supervisor.py's TRACK and HELD are the Python ones, and
   _kalman exports these as TRACK_STATE and HELD_STATE so that the two are held equal
   (Supervisor._compiled_plan takes no compiled period where they differ;
   tests/test_paper_period.py asserts them equal). */
#ifndef UWOC_LOCK_STATES_H
#define UWOC_LOCK_STATES_H
#define UWOC_LOCK_TRACK 0
#define UWOC_LOCK_HELD 4
#endif
