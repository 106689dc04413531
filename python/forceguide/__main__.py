from forceguide.cli import main

main()
