# Labels and timeouts of the GoogleTest cases, applied after gtest_discover_tests has listed them (this file is
# included by CTest after the discovered tests; tests/CMakeLists.txt). Every discovered case is labelled `unit`; the
# cases below also `long`: they take seconds each in the release build and 10 to 50 times longer under the
# sanitizers, whose test preset (CMakePresets.json) leaves out the label `long` (shorter tests run the same code
# paths there). A name that is not a test is an error, reported by the test ctest.labels_name_real_tests.
set(EMFF_LONG_CXX_TESTS
  RotatingFrameChart.ReducedDynamicsFollowTheInertialIntegration
  ClosedLoopSimulation.PeaksMatchABruteForceSearchOfTheDenseOutput
  RiccatiReference.RandomSystemsAgreeWithNewtonKleinmanAndHamiltonian
  TwoCraftCrossValidation.SameInitialConditionsGiveTheSameOpenLoopTrajectories
  StabilityBoundary.PredictionAndSimulationAgreeAwayFromTheTransition
  NCraftModel.LongRunsConserveMomentumAndEnergyToTheTolerance
  StabilityBoundary.FindsEveryTransitionNotOnlyTheFirst
  StabilityBoundary.SaysSoWhenNothingFails
  StabilityBoundary.FindsTheEquilibriumBoundaryThatTheSymmetricRunsHide
  GyroscopicStiffening.TiltedStartNutatesAtTheLinearizationsFrequency
  FinalEquilibrium.PredictedStableOffsetsFollowFromTheHandDerivation
  FinalEquilibrium.WithoutStoredMomentumTheLoopEndsOnTheNominal
  FormationClosedLoop.ThreeCraftConvergeAndTheMomentumBudgetCloses
  Verdicts.TheDefaultScanFindsTheCheapDesignsEdgeThatABisectionOfLongRunsFinds
  Verdicts.ASaturatedFailureNamesTheActuatorAndConvergesWithoutTheLimit
  FormationClosedLoop.WithThePairsWeightsTheCentreCraftsYawDiverges
  FormationClosedLoop.NonlinearMinusLinearIsSecondOrder
  FormationBoundary.ThePairThroughTheNCraftPathConvergesFrom35PercentAndNotFrom40
  FormationBoundary.AScaledStartAtOneHundredPercentIsThatStartsRun
  FormationBoundary.TwoThreadsGiveTheSameTrialsAsOne
  RiccatiScaling.WhatScalingBuysOnThePaperModel
  RiccatiScaling.WhatScalingBuys
  SteadySpinLqr.IndependentNewtonKleinmanAgreesWithSlicot
  FormationTrim.RandomPlanarArrays
  StabilityBoundary.UnresolvedTrialsAreBracketedAndDoNotEndTheSearch
  StabilityBoundary.GridPointsAreWholeMultiplesOfTheStep
  ClosedLoopSimulation.PaperTenPercentRunConvergesForEveryCostLevel
  ClosedLoopSimulation.ConvergesAsTheToleranceTightens
  ClosedLoopSimulation.FinalWheelMomentaEqualTheConservationPrediction
  FormationLqr.ThePairsSpectrumIsThePapersAtEveryCostLevel
  FormationSimulation.AdamsAndBdfAgree
  FormationNearField.MomentumChangesOnlyByTheExternalImpulseUpToTheQuadraturesError
)
foreach(name IN LISTS EMFF_LONG_CXX_TESTS)
  set_tests_properties(${name} PROPERTIES LABELS "unit;long" TIMEOUT @EMFF_LONG_UNIT_TIMEOUT@)
endforeach()
