from sat_replay.cli.app import main

main()
