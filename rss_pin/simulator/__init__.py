"""The simulator loop (paper Fig. 2 for both platforms): the lab layout (:mod:`.lab`), contact
(:mod:`.contact`), the spacecraft as rigid bodies (:mod:`.bodies`, free or Clohessy-Wiltshire
:mod:`.orbit`), the emulated lab (:mod:`.emulator`), delay compensation (:mod:`.delay`), the
docking run's configuration (:mod:`.config`) and the loop itself (:mod:`.loop`)."""
