# A sparse binary code of one map at one step of a sequence: the k units that won the
# k-WTA competition (thesis 5.1.2) are 1, all others 0. Published every step while a grasp
# unfolds (live, evolving activity) and once more with final = true at the grasp's END.

# Areas (thesis Fig. 5.1).
string AREA_F5 = "F5"       # motor MSOM (F5_mir), 12x12 by default
string AREA_STSP = "STSp"   # view-dependent visual MSOM, 16x16 by default
string AREA_STSA = "STSa"   # view-invariant SOM with lateral weights

std_msgs/Header header      # stamp: simulation time of the step the code belongs to
string area                 # one of the AREA_* constants
uint16 rows                 # map height in units
uint16 cols                 # map width in units; units are numbered row-major, 0 .. rows*cols-1
uint16 k                    # number of winners; len(active) == k
uint16[] active             # indices of the active (1) units, ascending, each < rows*cols
float32[] activations       # optional: per-unit activation (rows*cols values), empty if not sent
uint32 sequence_id          # the grasp sequence this code belongs to (from its GraspEvent)
uint32 step                 # 0-based step within the sequence
uint16 perspective          # the view the code was made from, degrees (F5: 0); the
                            # sequence's own view except on stsp/views
bool final                  # true for the sequence response: the code after the last step
uint32 missing_steps        # final: how many of the sequence's END.steps inputs never came
                            # (0: complete; > 0: made from fewer inputs - not the true code)
